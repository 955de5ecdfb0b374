// libFuzzer target for torso files (resources/plant/robian-torso.json, docs/plant.md), through
// load_torso_config on a regular file, as robian-board and the experiment read them.
#include "plant/torso_config.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = robian::fuzz::write_input(data, size, robian::fuzz::scratch() / "fuzz-torso.json");
  robian::fuzz::refuses_cleanly([&] { (void)robian::load_torso_config(path); }, "fuzz-torso.json");
  return 0;
}
