// Reading JSON files with errors that say which file and where it is broken. Every JSON loader in
// facecap (layouts, rigs, expressions, predicates, setups, takes) goes through here.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

namespace facecap {

// Parses `text`; throws facecap::Error "<source>: not valid JSON at byte N (reason)".
nlohmann::json ParseJsonText(const std::string& text, const std::string& source);
// Reads and parses the file at `path`. Throws facecap::Error "<path>: cannot open the <what>
// (No such file or directory)" or the parse error above.
nlohmann::json ReadJsonFile(const std::string& path, const std::string& what);
// An integer field in [min, max]. Throws facecap::Error "<where>: must be an integer" for a
// non-integer (3.5, "3", a float too large to be exact) and "<where>: 1099511627776 is outside
// [0, 2147483647]" for a value out of range: never truncated as get<int>() would.
int JsonInt(const nlohmann::json& value, const std::string& where, long long min = INT32_MIN,
            long long max = INT32_MAX);

}  // namespace facecap
