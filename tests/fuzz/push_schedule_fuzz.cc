// libFuzzer target for push schedules (resources/pushes/, docs/plant.md), through
// load_push_schedule on a regular file; what loads is validated as a run would.
#include "plant/pushes.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = robian::fuzz::write_input(data, size, robian::fuzz::scratch() / "fuzz-pushes.json");
  robian::fuzz::refuses_cleanly([&] { robian::load_push_schedule(path).validate(); }, "fuzz-pushes.json");
  return 0;
}
