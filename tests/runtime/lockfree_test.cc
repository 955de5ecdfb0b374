// Lock-free publication under stress: the triple buffer never shows a half-written value, the
// broadcast ring hands out whole records in order and counts what a slow reader lost. Also run
// under ThreadSanitizer (runtime_tsan_tests).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <thread>
#include <vector>

#include "telemetry/lockfree.h"
#include "telemetry/telemetry.h"

namespace robian {
namespace {

// ---- lock-free publication ----

// Every published vector holds one value throughout; a torn read would mix two.
TEST(TripleBuffer, ReaderNeverSeesAHalfWrittenValue) {
  constexpr int kSize = 4096;
  TripleBuffer<std::vector<double>> buffer(std::vector<double>(kSize, 0.0));
  std::atomic<bool> done{false}, reading{false};
  std::thread writer([&] {
    // From when the reader polls: on a loaded machine the writer could otherwise finish before
    // the reader's first look (measured once beside the suite at -j2: no read at all).
    while (!reading.load()) std::this_thread::yield();
    for (int v = 1; v <= 20000; ++v) {
      if (v % 1000 == 0) std::this_thread::yield();
      auto& back = buffer.back();
      for (double& x : back) x = v;
      buffer.publish();
    }
    done = true;
  });
  long torn = 0, reads = 0;
  double last = 0.0;
  bool regressed = false;
  reading = true;
  while (!done.load()) {
    if (!buffer.update()) continue;
    const auto& front = buffer.front();
    ++reads;
    for (double x : front) torn += x != front[0];
    regressed = regressed || front[0] < last;
    last = front[0];
  }
  writer.join();
  buffer.update();
  EXPECT_EQ(torn, 0);
  EXPECT_FALSE(regressed);
  EXPECT_GT(reads, 0);
  EXPECT_EQ(buffer.front()[0], 20000.0);  // the newest value is never lost
}

TEST(BroadcastRing, ReadersGetWholeRecordsInOrderAndCountWhatTheyLost) {
  struct Record {
    std::uint64_t index;
    std::uint64_t copies[15];
  };
  RecordStream<Record> stream(64);
  constexpr std::uint64_t kRecords = 200000;
  std::thread writer([&] {
    for (std::uint64_t i = 0; i < kRecords; ++i) {
      Record r{i, {}};
      for (auto& c : r.copies) c = i;
      stream.write(r);
    }
  });
  RecordStream<Record>::Reader reader(stream);
  std::uint64_t got = 0, torn = 0, next_min = 0;
  bool out_of_order = false;
  while (got + reader.lost() < kRecords) {
    reader.drain([&](const Record& r) {
      for (auto c : r.copies) torn += c != r.index;
      out_of_order = out_of_order || r.index < next_min;
      next_min = r.index + 1;
      ++got;
    });
    if (got > 0 && next_min == kRecords) break;
  }
  writer.join();
  EXPECT_EQ(torn, 0u);
  EXPECT_FALSE(out_of_order);
  EXPECT_GT(got, 0u);
  EXPECT_EQ(next_min, kRecords);  // the last record always arrives
  EXPECT_LE(got + reader.lost(), kRecords + 1);
}

TEST(BroadcastRing, AReaderThatKeepsUpLosesNothing) {
  RecordStream<TaskEvent> stream(16);
  RecordStream<TaskEvent>::Reader reader(stream);
  std::uint64_t seen = 0;
  for (std::uint64_t i = 0; i < 100; ++i) {
    stream.write(TaskEvent{i, Task::kPropagation, 0, 0, 0, 0});
    reader.drain([&](const TaskEvent& e) { EXPECT_EQ(e.index, seen++); });
  }
  EXPECT_EQ(seen, 100u);
  EXPECT_EQ(reader.lost(), 0u);
}

}  // namespace
}  // namespace robian
