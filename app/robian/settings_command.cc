// robian settings [--markdown] [--config EXPERIMENT.json]
//
// Lists the experiment file's keys from the key table (runtime/experiment_keys.h): each one's
// kind, range, unit, what its absence means and what it is; with --config, the value that file
// has at each. --markdown prints docs/settings.md's table.
#include <iomanip>
#include <iostream>
#include <string>

#include "app/robian/commands.h"
#include "runtime/experiment_config.h"
#include "runtime/experiment_keys.h"

namespace robian::cli {
namespace {

struct SettingsOptions {
  bool markdown = false;
  std::string config;
};

int run_settings(const SettingsOptions& o) {
  if (o.markdown && !o.config.empty())
    throw std::invalid_argument("--markdown prints the table of every file; drop --config");
  if (o.markdown) {
    std::cout << experiment_keys_markdown();
    return 0;
  }
  std::optional<ExperimentConfig> config;
  if (!o.config.empty()) config = load_experiment(o.config);
  for (const ExperimentKey& k : experiment_keys()) {
    if (k.kind == KeyKind::kObject) continue;
    const std::string kind =
        k.kind == KeyKind::kChoice ? std::string(k.choices) : std::string(to_string(k.kind));
    std::cout << std::left << std::setw(36) << k.path << " " << std::setw(34) << kind << " " << std::setw(24)
              << range_text(k) << " " << std::setw(3) << k.unit << " ";
    if (config)
      std::cout << key_value(k, *config).dump();
    else
      std::cout << "default: " << (k.plain ? nlohmann::json(k.plain_default()).dump() : k.absent);
    std::cout << "\n";
  }
  return 0;
}

}  // namespace

Runner add_settings_command(CLI::App& app) {
  auto o = std::make_shared<SettingsOptions>();
  CLI::App* settings = app.add_subcommand(
      "settings", "List the experiment file's keys: kind, range, unit and default (docs/settings.md)");
  settings->add_flag("--markdown", o->markdown, "print docs/settings.md's table");
  settings->add_option("--config", o->config, "show the values this experiment file has");
  return [settings, o]() -> int {
    if (!settings->parsed()) return -1;
    return run_settings(*o);
  };
}

}  // namespace robian::cli
