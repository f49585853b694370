// The exception type for violated preconditions and malformed input (STYLE.md, "Bad input").
#pragma once

#include <stdexcept>
#include <string>

namespace facecap {

// Thrown for bad input a user can act on; the message names what was wrong and where
// ("face.obj: vertex 12 has a NaN coordinate"). The app catches it at a job or frame boundary.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace facecap
