#include "facecap/calib/rig_yaml_subset.h"

#include <cctype>
#include <sstream>
#include <vector>

#include "facecap/core/error.h"

namespace facecap::calib {
namespace {

bool IsNumberChar(char c) {
  return std::isdigit(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '+' || c == 'e' || c == 'E';
}

// A plain (unquoted) scalar: printable text, not starting like another YAML node, no flow brackets.
bool IsPlainScalarChar(char c) { return c >= 0x20 && c <= 0x7e && c != '{' && c != '}' && c != '[' && c != ']'; }
bool StartsAnotherNode(char c) { return std::string("!&*|>%@`',").find(c) != std::string::npos; }

std::string Trimmed(const std::string& s) {
  const size_t b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const size_t e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

// The items of a flow sequence between '[' and ']' (or the end of the line): numbers and commas.
// Returns where the sequence ends (the index of ']') or npos when it goes on to the next line.
size_t CheckSequenceItems(const std::string& s, size_t from, const std::string& fail) {
  for (size_t i = from; i < s.size(); ++i) {
    const char c = s[i];
    if (c == ']') return i;
    if (!(IsNumberChar(c) || c == ',' || c == ' ' || c == '\t' || c == '\r'))
      throw Error(fail + "'" + std::string(1, c) + "' inside a sequence of numbers");
  }
  return std::string::npos;
}

}  // namespace

void CheckRigYamlSubset(const std::string& text, const std::string& where) {
  const size_t first = text.find_first_not_of(" \t\r\n");
  if (first != std::string::npos && (text[first] == '<' || text[first] == '{')) return;
  std::istringstream in(text);
  std::string line;
  std::vector<size_t> indents;  // the indentation of each open map, outermost first
  bool in_sequence = false;     // inside a flow sequence that goes on over lines
  bool opens_map = false;       // the last key had no value: a nested map may follow
  for (long n = 1; std::getline(in, line); ++n) {
    const std::string fail = where + ": line " + std::to_string(n) + ": ";
    if (line.find('\0') != std::string::npos || line.find('\t') != std::string::npos)
      throw Error(fail + "a tab or NUL character (a rig file uses spaces)");
    const std::string body = Trimmed(line);
    if (body.empty() || body[0] == '#') continue;
    if (in_sequence) {
      const size_t end = CheckSequenceItems(body, 0, fail);
      if (end != std::string::npos) {
        in_sequence = false;
        if (!Trimmed(body.substr(end + 1)).empty()) throw Error(fail + "text after the closing ']'");
      }
      continue;
    }
    if (n == 1 && body.rfind("%YAML", 0) == 0) continue;
    if (body == "---" || body == "...") continue;
    const size_t indent = line.find_first_not_of(' ');
    const size_t colon = body.find(':');
    if (colon == std::string::npos || colon == 0)
      throw Error(fail + "expected 'key: value', found \"" + body.substr(0, 40) + "\"");
    const std::string key = Trimmed(body.substr(0, colon));
    for (char c : key)
      if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_'))
        throw Error(fail + "the key \"" + key.substr(0, 40) + "\" holds '" + std::string(1, c) + "'");
    // Indentation: deeper only right after a key that opened a map, else back to an open level.
    if (indents.empty() || (opens_map && indent > indents.back())) {
      indents.push_back(indent);
    } else {
      while (!indents.empty() && indent < indents.back()) indents.pop_back();
      if (indents.empty() || indent != indents.back())
        throw Error(fail + "indentation does not match any enclosing map");
    }
    const std::string value = Trimmed(body.substr(colon + 1));
    opens_map = value.empty() || value == "!!opencv-matrix";
    if (opens_map) continue;
    if (value[0] == '[') {
      const size_t end = CheckSequenceItems(value, 1, fail);
      in_sequence = end == std::string::npos;
      if (!in_sequence && !Trimmed(value.substr(end + 1)).empty()) throw Error(fail + "text after the closing ']'");
    } else if (value[0] == '"') {
      if (value.size() < 2 || value.back() != '"') throw Error(fail + "a quoted string that does not end on its line");
    } else {
      if (StartsAnotherNode(value[0]))
        throw Error(fail + "'" + std::string(1, value[0]) + "' starting the value of '" + key + "'");
      for (char c : value)
        if (!IsPlainScalarChar(c)) throw Error(fail + "'" + std::string(1, c) + "' in the value of '" + key + "'");
    }
  }
  if (in_sequence) throw Error(where + ": the file ends inside a sequence of numbers (no closing ']')");
}

}  // namespace facecap::calib
