#include "facecap/core/json_file.h"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "facecap/core/error.h"

namespace facecap {

nlohmann::json ParseJsonText(const std::string& text, const std::string& source) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    // e.what() is "[json.exception.parse_error.101] parse error at line 1, column 12: ..."
    std::string reason = e.what();
    const size_t colon = reason.find("parse error");
    if (colon != std::string::npos) reason = reason.substr(colon);
    throw Error(source + ": not valid JSON at byte " + std::to_string(e.byte) + " (" + reason + ")");
  } catch (const nlohmann::json::exception& e) {  // e.g. a number too large for a double
    throw Error(source + ": not valid JSON (" + e.what() + ")");
  }
}

nlohmann::json ReadJsonFile(const std::string& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open the " + what + " (" + std::strerror(errno) + ")");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw Error(path + ": read failed for the " + what);
  return ParseJsonText(text.str(), path);
}

int JsonInt(const nlohmann::json& value, const std::string& where, long long min, long long max) {
  long long v = 0;
  if (value.is_number_unsigned()) {
    const auto u = value.get<unsigned long long>();
    if (u > static_cast<unsigned long long>(INT64_MAX))
      throw Error(where + ": " + std::to_string(u) + " is outside [" + std::to_string(min) + ", " +
                  std::to_string(max) + "]");
    v = static_cast<long long>(u);
  } else if (value.is_number_integer()) {
    v = value.get<long long>();
  } else {
    throw Error(where + ": must be an integer");
  }
  if (v < min || v > max)
    throw Error(where + ": " + std::to_string(v) + " is outside [" + std::to_string(min) + ", " + std::to_string(max) +
                "]");
  return static_cast<int>(v);
}

}  // namespace facecap
