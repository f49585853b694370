// Small helpers shared by the test suites.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>

namespace facecap::testing {

// A fresh scratch folder for one test: FACECAP_TEST_TMP/<name>, emptied first.
inline std::string ScratchDir(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::path(FACECAP_TEST_TMP) / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

inline void WriteText(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

}  // namespace facecap::testing
