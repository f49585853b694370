// The YAML that a rig file may hold, checked before OpenCV's parser sees it.
//
// OpenCV 4.6's YAML parser (cv::FileStorage) never returns on some malformed files (fuzz/rig_yaml
// found "%YAML:1.0\n s: 3\n1 (-\n" and "%YAML:1.0\n  1 (\n"). A rig file is a small, regular
// document, so it is checked against the subset cv::FileStorage writes for one (and a person
// editing it keeps): a mapping of `key: value` lines, nested maps by indentation, scalars (numbers,
// plain words, quoted strings), `!!opencv-matrix` tags and flow sequences of numbers that may span
// lines. Anything else is refused with its line number before any parser runs.
#pragma once

#include <string>

namespace facecap::calib {

// Throws facecap::Error "<where>: line N: <what is wrong>" when `text` is outside the subset.
// Text whose first non-blank character is '<' (XML) or '{' (JSON) is left to OpenCV unchecked.
void CheckRigYamlSubset(const std::string& text, const std::string& where);

}  // namespace facecap::calib
