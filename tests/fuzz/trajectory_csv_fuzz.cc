// libFuzzer target for trajectory CSV files (docs/cli.md, robian grad): the first byte picks the
// network's inputs (1-8) and outputs (1-4), the rest is the file.
#include "engine/trajectory.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const int inputs = 1 + data[0] % 8, outputs = 1 + (data[0] >> 3) % 4;
  const std::string_view text(reinterpret_cast<const char*>(data + 1), size - 1);
  robian::fuzz::refuses_cleanly(
      [&] {
        const robian::Trajectory t =
            robian::parse_trajectory_csv(text, "fuzz-trajectory.csv", inputs, outputs);
        if (t.steps() == 0) std::abort();  // a trajectory has at least one row
      },
      "fuzz-trajectory.csv");
  return 0;
}
