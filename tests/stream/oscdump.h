// liblo's oscdump (Debian liblo-tools) as a real OSC receiver for tests: started on a free UDP port
// of the loopback, its output parsed into messages, stopped by its own process id.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace facecap::testing {

inline bool HaveOscdump() { return std::system("command -v oscdump > /dev/null 2>&1") == 0; }

// A UDP port nobody is bound to right now (the kernel's pick).
inline int FreeUdpPort() {
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a));
  socklen_t len = sizeof(a);
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  close(fd);
  return ntohs(a.sin_port);
}

// One received message: its address, type tags and arguments as text.
struct OscMessage {
  std::string path, types;
  std::vector<std::string> args;
  double Float(size_t i) const { return std::stod(args.at(i)); }
  std::string String(size_t i) const {  // oscdump quotes strings
    std::string s = args.at(i);
    if (s.size() >= 2 && s.front() == '"' && s.back() == '"') s = s.substr(1, s.size() - 2);
    return s;
  }
};

class Oscdump {
 public:
  // Starts `oscdump -L PORT` writing to `out_path`; waits until it listens.
  Oscdump(int port, std::string out_path) : port_(port), out_path_(std::move(out_path)) {
    const std::string pid_path = out_path_ + ".pid";
    const std::string cmd =
        "oscdump -L " + std::to_string(port) + " > '" + out_path_ + "' 2>&1 & echo $! > '" + pid_path + "'";
    if (std::system(cmd.c_str()) != 0) return;
    std::ifstream(pid_path) >> pid_;
    std::this_thread::sleep_for(std::chrono::milliseconds(400));  // let it bind the port
  }
  ~Oscdump() { Stop(); }
  bool running() const { return pid_ > 0; }
  void Stop() {
    if (pid_ > 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the last datagrams
      kill(pid_, SIGTERM);
      pid_ = -1;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  }
  // Every message line: "[timetag] /path types arg arg ...". Bundle markers are skipped.
  std::vector<OscMessage> Messages() const {
    std::vector<OscMessage> out;
    std::ifstream in(out_path_);
    std::string line;
    while (std::getline(in, line)) {
      std::istringstream row(line);
      std::string word;
      OscMessage m;
      while (row >> word) {
        if (m.path.empty()) {
          if (word[0] == '/') m.path = word;
          continue;
        }
        if (m.types.empty() && m.args.empty()) {
          m.types = word;
          continue;
        }
        if (word[0] == '"') {  // a quoted string may hold spaces
          std::string rest = word;
          while (rest.size() < 2 || rest.back() != '"') {
            std::string more;
            if (!(row >> more)) break;
            rest += " " + more;
          }
          word = rest;
        }
        m.args.push_back(word);
      }
      if (!m.path.empty()) out.push_back(m);
    }
    return out;
  }
  // The raw output, for failure messages.
  std::string Text() const {
    std::ifstream in(out_path_);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }

 private:
  int port_;
  std::string out_path_;
  int pid_ = -1;
};

}  // namespace facecap::testing
