#include "app/command.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>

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

namespace {

std::string Range(double min, double max, bool whole) {
  auto num = [&](double v) {
    char buf[48];
    std::snprintf(buf, sizeof buf, whole ? "%.0f" : "%g", v);
    return std::string(buf);
  };
  const bool low = min > -std::numeric_limits<double>::max() && min > std::numeric_limits<int>::min();
  const bool high = max < std::numeric_limits<double>::max() && max < std::numeric_limits<int>::max();
  if (low && high) return "between " + num(min) + " and " + num(max);
  if (low) return ">= " + num(min);
  if (high) return "<= " + num(max);
  return whole ? "a whole number that fits in 32 bits" : "a finite number";
}

}  // namespace

int ParseIntOption(const std::string& option, const std::string& v, int min, int max) {
  char* end = nullptr;
  errno = 0;
  const long long n = std::strtoll(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0' || std::isspace(static_cast<unsigned char>(v[0])))
    throw Error(option + " expects a whole number, got '" + v + "'");
  if (errno == ERANGE || n < min || n > max) throw Error(option + " must be " + Range(min, max, true) + ", got " + v);
  return static_cast<int>(n);
}

double ParseDoubleOption(const std::string& option, const std::string& v, double min, double max) {
  char* end = nullptr;
  const double x = std::strtod(v.c_str(), &end);
  if (v.empty() || *end != '\0' || std::isspace(static_cast<unsigned char>(v[0])))
    throw Error(option + " expects a number, got '" + v + "'");
  if (!std::isfinite(x) || x < min || x > max)
    throw Error(option + " must be " + Range(min, max, false) + ", got " + v);
  return x;
}

int Args::GetInt(const std::string& key, int fallback, int min, int max) const {
  return Has(key) ? ParseIntOption("--" + key, Get(key), min, max) : fallback;
}

double Args::GetDouble(const std::string& key, double fallback, double min, double max) const {
  return Has(key) ? ParseDoubleOption("--" + key, Get(key), min, max) : fallback;
}

std::map<std::string, Command>& CommandRegistry() {
  static std::map<std::string, Command> registry;
  return registry;
}

CommandRegistrar::CommandRegistrar(Command command) { CommandRegistry()[command.name] = std::move(command); }

}  // namespace facecap::app
