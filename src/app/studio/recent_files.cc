#include "app/studio/recent_files.h"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "facecap/core/error.h"
#include "facecap/core/file_io.h"

namespace facecap::app {
namespace {

std::string ConfigPath() {
  std::string base;
  if (const char* x = std::getenv("XDG_CONFIG_HOME"))
    base = x;
  else if (const char* h = std::getenv("HOME"))
    base = std::string(h) + "/.config";
  else
    return {};
  return base + "/facecap/recent.json";
}

}  // namespace

void RecentFiles::Load() {
  paths_.clear();
  std::ifstream in(ConfigPath());
  if (!in) return;
  try {
    const auto j = nlohmann::json::parse(in);
    for (const auto& p : j.at("recent")) paths_.push_back(p.get<std::string>());
  } catch (const std::exception&) {
    paths_.clear();
  }
}

std::string RecentFiles::Add(const std::string& path) {
  if (path.empty()) return {};  // the built-in default face has no file to reopen
  paths_.erase(std::remove(paths_.begin(), paths_.end(), path), paths_.end());
  paths_.insert(paths_.begin(), path);
  if (paths_.size() > 10) paths_.resize(10);
  const std::string file = ConfigPath();
  if (file.empty()) return {};
  std::error_code ec;
  std::filesystem::create_directories(std::filesystem::path(file).parent_path(), ec);
  try {
    // Atomic (issue 15): a full disk or a crash leaves the previous list, never half of one.
    WriteFileAtomically(file, nlohmann::json{{"recent", paths_}}.dump(2) + "\n");
  } catch (const Error& e) {
    return std::string("recent files not saved: ") + e.what();
  }
  return {};
}

}  // namespace facecap::app
