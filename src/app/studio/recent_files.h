// Recently opened files, kept in $XDG_CONFIG_HOME/facecap/recent.json (or ~/.config/...).
#pragma once

#include <string>
#include <vector>

namespace facecap::app {

class RecentFiles {
 public:
  void Load();  // a missing or malformed file gives an empty list
  // Moves `path` to the front, keeps 10 and saves them atomically (core/file_io.h). Returns why the
  // list could not be saved (the previous file is then unchanged), empty on success.
  std::string Add(const std::string& path);
  const std::vector<std::string>& Paths() const { return paths_; }

 private:
  std::vector<std::string> paths_;
};

}  // namespace facecap::app
