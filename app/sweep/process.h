// Child processes for the sweep: starting a program with its output in files, waiting for it while
// passing SIGINT and SIGTERM on, and the last line a program left in a file.
#pragma once

#include <sys/types.h>

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace robian::sweep {

// From here on SIGINT and SIGTERM only record themselves (stop_signal()), without SA_RESTART, so
// that a blocking wait returns and the caller can pass the signal on and record what happened.
void catch_stop_signals();
void restore_stop_signals();
int stop_signal();  // the last one caught, 0 if none

// Starts argv (found on PATH) with stdout and stderr to the given files (empty: inherited);
// throws naming the program when it cannot start.
pid_t spawn(const std::vector<std::string>& argv, const std::filesystem::path& out,
            const std::filesystem::path& err);

// Waits for the child, passing a caught stop signal on to it once, calling tick every 50 ms if
// given (every 50 ms); returns the exit status in the shell's convention (128 + N for a signal N).
int wait_passing_signals(pid_t pid, const std::function<void()>& tick = {});

// The last non-blank line of a text file (cut at 500 characters), empty if none or unreadable.
std::string last_line(const std::filesystem::path& file);

}  // namespace robian::sweep
