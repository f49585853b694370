// The facecap command line: each subcommand lives in its own file in src/app/commands/ and
// registers itself with FACECAP_COMMAND. `facecap <command> --help` prints its usage.
#pragma once

#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace facecap::app {

// Parsed `--key value` / `--flag` arguments of one subcommand. Unknown keys are an error so a
// typo never runs with a default silently.
class Args {
 public:
  // Parses argv after the command name. `flags` take no value; `options` take one value and may
  // repeat (Values()). Throws facecap::Error naming an unknown or incomplete argument.
  Args(const std::vector<std::string>& argv, const std::vector<std::string>& options,
       const std::vector<std::string>& flags);

  bool Has(const std::string& key) const;
  std::string Get(const std::string& key, const std::string& fallback = "") const;
  std::string Require(const std::string& key) const;  // throws facecap::Error when absent
  std::vector<std::string> Values(const std::string& key) const;
  // A whole number in [min, max] (the fallback when absent). Throws facecap::Error naming the option
  // for a non-number, trailing characters, or a value out of range (never wraps or truncates).
  int GetInt(const std::string& key, int fallback, int min = std::numeric_limits<int>::min(),
             int max = std::numeric_limits<int>::max()) const;
  // A finite number in [min, max] (the fallback when absent); throws like GetInt (NaN, inf refused).
  double GetDouble(const std::string& key, double fallback, double min = -std::numeric_limits<double>::max(),
                   double max = std::numeric_limits<double>::max()) const;

 private:
  std::map<std::string, std::vector<std::string>> values_;
};

// The strict number parsers behind Args::GetInt/GetDouble, for any option's text (the studio's
// start-up options too): `option` names it in the message ("--frames expects a whole number, got
// 'x'"). Trailing characters, wrap-around, NaN/inf and values outside [min, max] throw facecap::Error.
int ParseIntOption(const std::string& option, const std::string& text, int min = std::numeric_limits<int>::min(),
                   int max = std::numeric_limits<int>::max());
double ParseDoubleOption(const std::string& option, const std::string& text,
                         double min = -std::numeric_limits<double>::max(),
                         double max = std::numeric_limits<double>::max());

struct Command {
  std::string name;
  std::string summary;  // one line, for `facecap --help`
  std::string usage;    // the full `--help` text
  // Runs the command; returns the process exit code. May throw facecap::Error.
  std::function<int(const std::vector<std::string>& argv)> run;
};

std::map<std::string, Command>& CommandRegistry();

struct CommandRegistrar {
  explicit CommandRegistrar(Command command);
};

}  // namespace facecap::app

#define FACECAP_CONCAT_INNER(a, b) a##b
#define FACECAP_CONCAT(a, b) FACECAP_CONCAT_INNER(a, b)
// Registers a Command at static-initialisation time: FACECAP_COMMAND({"name", "summary", "usage", fn});
#define FACECAP_COMMAND(...) \
  static ::facecap::app::CommandRegistrar FACECAP_CONCAT(facecap_command_, __LINE__)(__VA_ARGS__)
