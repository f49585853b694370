// Recently opened files, kept in $XDG_CONFIG_HOME/facecap/recent.json (or ~/.config/...).
#pragma once

#include <string>
#include <vector>

namespace facecap::app {

class RecentFiles {
 public:
  void Load();                        // a missing or malformed file gives an empty list
  void Add(const std::string& path);  // moves it to the front, keeps 10, saves
  const std::vector<std::string>& Paths() const { return paths_; }

 private:
  std::vector<std::string> paths_;
};

}  // namespace facecap::app
