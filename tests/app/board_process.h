// robian-board as a child process of a test: started on a port the kernel chooses, its output
// in a file, stopped by SIGINT.
#pragma once

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "plant/link/udp_socket.h"

namespace robian::testing {

// robian-board on a port the kernel chooses (--port 0), which its first line names; its output
// in a file; stopped by SIGINT when done.
class BoardProcess {
 public:
  // `board`: the robian-board executable; `args`: its options after --port 0.
  explicit BoardProcess(const std::string& board,
                        std::vector<std::string> args = {"--hold", "0.05", "--stop", "0.5"}) {
    log_ = ::testing::TempDir() + "board-" + std::to_string(getpid()) + "-" + std::to_string(next_log_++) +
           ".log";
    std::fflush(stdout);  // or the child's freopen writes the parent's pending output again
    pid_ = fork();
    if (pid_ == 0) {
      std::freopen(log_.c_str(), "w", stdout);
      std::vector<std::string> all = {board, "--port", "0"};
      all.insert(all.end(), args.begin(), args.end());
      std::vector<char*> argv;
      for (auto& a : all) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(board.c_str(), argv.data());
      _exit(127);
    }
    const std::string serving = "serving on 127.0.0.1:";
    for (int i = 0; i < 250 && port_ == 0; ++i) {
      const std::string text = output();
      const auto at = text.find(serving);
      if (at != std::string::npos && text.find(',', at) != std::string::npos)
        port_ = std::stoi(text.substr(at + serving.size()));
      else
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (port_ == 0) ADD_FAILURE() << "robian-board did not say where it serves: " << output();
  }
  ~BoardProcess() {
    if (pid_ > 0) finish();
  }
  Endpoint endpoint() const { return Endpoint{0x7F000001, static_cast<std::uint16_t>(port_)}; }
  void pause() { kill(pid_, SIGSTOP); }
  void resume() { kill(pid_, SIGCONT); }
  // Stops it and returns its exit status; output() then holds its summary.
  int finish() {
    kill(pid_, SIGINT);
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  std::string output() const {
    std::ifstream in(log_);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }
  // The number before `name` in the summary ("..., 123 commands applied, ..."); a missing name
  // fails the test.
  long counter(const std::string& name) const {
    const std::string text = output();
    const auto at = text.find(" " + name + ",");
    if (at == std::string::npos) {
      ADD_FAILURE() << "no counter \"" << name << "\" in: " << text;
      return 0;
    }
    const auto start = text.rfind(' ', at - 1);
    return std::stol(text.substr(start + 1, at - start - 1));
  }

 private:
  static inline int next_log_ = 0;
  int port_ = 0;
  pid_t pid_ = -1;
  std::string log_;
};

}  // namespace robian::testing
