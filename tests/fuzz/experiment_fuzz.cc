// libFuzzer target for experiment files (docs/experiment.md), through load_experiment on a
// regular file in a copy of the resources' layout (experiments/ beside plant/ and pushes/), so
// that the seeds from resources/experiments/ find their torso and schedule; what loads is
// validated and turned into the controller's settings as robian run would.
#include "runtime/experiment.h"
#include "tests/fuzz/fuzz_input.h"

namespace {
const std::filesystem::path& experiment_dir() {
  static const std::filesystem::path dir = [] {
    const auto root = robian::fuzz::scratch();
    for (const char* sub : {"plant", "pushes"})
      std::filesystem::copy(
          std::filesystem::path(ROBIAN_RESOURCES) / sub, root / sub,
          std::filesystem::copy_options::recursive | std::filesystem::copy_options::skip_existing);
    std::filesystem::create_directories(root / "experiments");
    return root / "experiments";
  }();
  return dir;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = robian::fuzz::write_input(data, size, experiment_dir() / "fuzz-experiment.json");
  robian::fuzz::refuses_cleanly(
      [&] {
        robian::ExperimentConfig c = robian::load_experiment(path);
        c.validate();
        (void)robian::controller_config(c, c.controller.error_mode);
      },
      "fuzz-experiment.json");
  return 0;
}
