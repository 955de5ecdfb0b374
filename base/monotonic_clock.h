// The monotonic clock the real-time code runs on (CLOCK_MONOTONIC, seconds as a double), and an
// absolute-deadline sleep on it: the periodic loops (the engine's threads, the board emulator)
// sleep until their next release, so that lateness never accumulates.
#pragma once

#include <time.h>

#include <cerrno>
#include <cmath>

namespace robian {

inline double monotonic_s() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

inline void sleep_until(double t) {
  timespec ts;
  ts.tv_sec = static_cast<time_t>(std::floor(t));
  ts.tv_nsec = static_cast<long>((t - std::floor(t)) * 1e9);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

}  // namespace robian
