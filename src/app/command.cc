#include "app/command.h"

#include <cstdlib>

#include "facecap/core/error.h"

namespace facecap::app {

Args::Args(const std::vector<std::string>& argv, const std::vector<std::string>& options,
           const std::vector<std::string>& flags) {
  auto contains = [](const std::vector<std::string>& list, const std::string& key) {
    for (const auto& k : list)
      if (k == key) return true;
    return false;
  };
  for (size_t i = 0; i < argv.size(); ++i) {
    const std::string& a = argv[i];
    if (a.rfind("--", 0) != 0) throw Error("unexpected argument '" + a + "' (see --help)");
    std::string key = a.substr(2), value;
    const size_t eq = key.find('=');
    const bool inline_value = eq != std::string::npos;
    if (inline_value) {
      value = key.substr(eq + 1);
      key = key.substr(0, eq);
    }
    if (contains(flags, key)) {
      if (inline_value) throw Error("--" + key + " takes no value");
      values_[key].push_back("1");
    } else if (contains(options, key)) {
      if (!inline_value) {
        if (i + 1 >= argv.size()) throw Error("--" + key + " needs a value");
        value = argv[++i];
      }
      values_[key].push_back(value);
    } else {
      throw Error("unknown option --" + key + " (see --help)");
    }
  }
}

bool Args::Has(const std::string& key) const { return values_.count(key) > 0; }

std::string Args::Get(const std::string& key, const std::string& fallback) const {
  auto it = values_.find(key);
  return it == values_.end() ? fallback : it->second.back();
}

std::string Args::Require(const std::string& key) const {
  if (!Has(key)) throw Error("missing required option --" + key + " (see --help)");
  return Get(key);
}

std::vector<std::string> Args::Values(const std::string& key) const {
  auto it = values_.find(key);
  return it == values_.end() ? std::vector<std::string>{} : it->second;
}

int Args::GetInt(const std::string& key, int fallback) const {
  if (!Has(key)) return fallback;
  const std::string v = Get(key);
  char* end = nullptr;
  const long n = std::strtol(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0') throw Error("--" + key + " expects a whole number, got '" + v + "'");
  return static_cast<int>(n);
}

double Args::GetDouble(const std::string& key, double fallback) const {
  if (!Has(key)) return fallback;
  const std::string v = Get(key);
  char* end = nullptr;
  const double x = std::strtod(v.c_str(), &end);
  if (v.empty() || *end != '\0') throw Error("--" + key + " expects a number, got '" + v + "'");
  return x;
}

std::map<std::string, Command>& CommandRegistry() {
  static std::map<std::string, Command> registry;
  return registry;
}

CommandRegistrar::CommandRegistrar(Command command) {
  CommandRegistry()[command.name] = std::move(command);
}

}  // namespace facecap::app
