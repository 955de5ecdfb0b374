// Running a real tool (robian, robian-board, robian-workbench) from a test: a scratch directory
// per test, which also holds its settings; the exit status, and what it printed.
#pragma once

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace robian::testing {

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

class CliTest : public ::testing::Test {
 protected:
  struct Result {
    int status;
    std::string out, err;
  };

  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("robian-cli-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  // The tool's settings (the workbench's recent networks) land in the scratch directory, never
  // in the user's own (XDG_CONFIG_HOME is where Qt and everything else on Linux keep them).
  Result run(const std::string& args) const {
    const std::string cmd = "XDG_CONFIG_HOME=" + (dir_ / "config").string() + " " + std::string(ROBIAN_CLI) +
                            " " + args + " >" + (dir_ / "out").string() + " 2>" + (dir_ / "err").string();
    const int raw = std::system(cmd.c_str());
    return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, slurp(dir_ / "out"), slurp(dir_ / "err")};
  }
  std::string path(const char* name) const { return (dir_ / name).string(); }

  std::filesystem::path dir_;
};

}  // namespace robian::testing
