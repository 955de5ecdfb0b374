// libFuzzer target for sweep grids (docs/sweeps.md), through load_grid on a regular file in a copy
// of the resources' layout (sweeps/ beside experiments/, plant/ and pushes/), so that the seeds
// from resources/sweeps/ find their experiment; every point that expands is checked by the
// experiment's reader, as robian sweep does before anything runs. Grids of more than 1000 points
// are refused early here (the limit is a parameter), to keep each input fast.
#include "app/sweep/grid.h"
#include "tests/fuzz/fuzz_input.h"

namespace {
const std::filesystem::path& sweep_dir() {
  static const std::filesystem::path dir = [] {
    const auto root = robian::fuzz::scratch();
    for (const char* sub : {"experiments", "plant", "pushes"})
      std::filesystem::copy(
          std::filesystem::path(ROBIAN_RESOURCES) / sub, root / sub,
          std::filesystem::copy_options::recursive | std::filesystem::copy_options::skip_existing);
    std::filesystem::create_directories(root / "sweeps");
    return root / "sweeps";
  }();
  return dir;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = robian::fuzz::write_input(data, size, sweep_dir() / "fuzz-grid.json");
  robian::fuzz::refuses_cleanly([&] { (void)robian::sweep::load_grid(path, 1000); }, "fuzz-grid.json");
  return 0;
}
