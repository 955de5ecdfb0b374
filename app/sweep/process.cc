#include "app/sweep/process.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "base/format.h"
#include "base/text_file.h"

extern char** environ;

namespace robian::sweep {
namespace {

namespace fs = std::filesystem;

std::atomic<int> g_signal{0};
extern "C" void on_stop_signal(int sig) { g_signal.store(sig); }

}  // namespace

void catch_stop_signals() {
  g_signal.store(0);
  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  for (int sig : {SIGINT, SIGTERM}) sigaction(sig, &action, nullptr);
}

void restore_stop_signals() {
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
}

int stop_signal() { return g_signal.load(); }

pid_t spawn(const std::vector<std::string>& argv, const fs::path& out, const fs::path& err) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (!out.empty())
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                     0644);
  if (!err.empty() && err == out)
    posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  else if (!err.empty())
    posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                     0644);
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) throw std::runtime_error(cat(argv[0], ": cannot start (", std::strerror(rc), ")"));
  return pid;
}

int wait_passing_signals(pid_t pid, const std::function<void()>& tick) {
  bool passed = false;
  for (;;) {
    int raw = 0;
    // Polled, never blocking: a stop signal that came just before a blocking wait would not be
    // passed on until the child ended by itself.
    const pid_t r = waitpid(pid, &raw, WNOHANG);
    if (r == pid) return WIFEXITED(raw) ? WEXITSTATUS(raw) : 128 + WTERMSIG(raw);
    if (r < 0 && errno != EINTR) return 127;
    if (const int sig = g_signal.load(); sig != 0 && !passed) {
      kill(pid, sig);
      passed = true;
    }
    if (r == 0) {
      if (tick) tick();
      std::this_thread::sleep_for(std::chrono::milliseconds(tick ? 50 : 5));
    }
  }
}

std::string last_line(const fs::path& file) {
  std::string text;
  try {
    text = read_text_file(file, std::size_t{16} << 20);
  } catch (const std::exception&) {
    return {};
  }
  std::istringstream in(text);
  std::string line, last;
  while (std::getline(in, line))
    if (line.find_first_not_of(" \t\r") != std::string::npos) last = line;
  return last.size() > 500 ? last.substr(0, 500) + "..." : last;
}

}  // namespace robian::sweep
