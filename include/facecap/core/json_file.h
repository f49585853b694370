// Reading JSON files with errors that say which file and where it is broken. Every JSON loader in
// facecap (layouts, rigs, expressions, predicates, setups, takes) goes through here.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace facecap {

// Parses `text`; throws facecap::Error "<source>: not valid JSON at byte N (reason)".
nlohmann::json ParseJsonText(const std::string& text, const std::string& source);
// Reads and parses the file at `path`. Throws facecap::Error "<path>: cannot open the <what>
// (No such file or directory)" or the parse error above.
nlohmann::json ReadJsonFile(const std::string& path, const std::string& what);

}  // namespace facecap
