// The experiment file's keys, in one table: each key's path, kind, range, default and meaning.
// The file's reader takes its ranges and defaults from it, the command line's `--set` and
// `robian settings` list it, the workbench builds its fields' ranges and its "More settings" from
// it, and docs/settings.md is made from it (`robian settings --markdown`; a test keeps the two
// equal). A setting that is one plain number is read from the table alone (`plain`), so adding
// one touches its struct's field, this table and nothing else: the workbench shows it in "More
// settings" (learning.guard.trip_floor_N was added so).
#pragma once

#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace robian {

struct ExperimentConfig;

enum class KeyKind { kObject, kNumber, kInteger, kBool, kText, kChoice, kList };
std::string_view to_string(KeyKind kind);

// When a setting matters: the workbench greys the others.
enum class Applies {
  kAlways,
  kLoopModel,  // the sensitivity and closed-loop modes, and the push estimate, have a loop model
  kReplay,     // learning.replay is on
};

struct ExperimentKey {
  std::string_view path{};  // "learning.guard.trip_above"
  KeyKind kind = KeyKind::kNumber;
  std::string_view label{};  // what it is, as the workbench's field says it
  // A number's or an integer's range [lo, hi]; open_lo excludes lo; lo_is_period: the range starts
  // at the propagation period (periods.propagation_s) instead of lo.
  double lo = 0.0, hi = 0.0;
  bool open_lo = false, lo_is_period = false;
  std::string_view unit{};  // "s", "N", ...; empty: none
  int decimals = 3;         // the precision a field shows it with
  Applies applies = Applies::kAlways;
  // What the key's absence means, for a key that is not a plain one: "required", "0 (off)", "the
  // torso file's delay". A plain key's default is its field's in a default ExperimentConfig.
  std::string absent{};
  std::string_view choices{};  // a choice's names, "paper | sensitivity | closed_loop"
  // The value a config has there, in the file's units; null where the key has none of its own.
  nlohmann::json (*value)(const ExperimentConfig&) = nullptr;
  // A plain number: its field, which the reader sets from the file (or its default) with no code
  // of its own. Null: the reader reads the key itself, with this table's range.
  double& (*plain)(ExperimentConfig&) = nullptr;

  bool required() const { return absent == "required"; }
  // The default of a plain key (its field in a default ExperimentConfig).
  double plain_default() const;
  // The range's lower end for an experiment whose propagation period is `period_s`.
  double lower(double period_s) const { return lo_is_period ? period_s : lo; }
  std::string_view parent() const;  // "learning.guard"; "" at the top
  std::string_view leaf() const;    // "trip_above"
};

std::span<const ExperimentKey> experiment_keys();
// The key at `path`, or null.
const ExperimentKey* find_experiment_key(std::string_view path);
// The keys directly inside `parent` ("" for the top), in the table's order: what the reader's
// only_keys accepts there.
std::vector<std::string_view> experiment_key_children(std::string_view parent);

// The value `config` has at `key`, in the file's units (null where the key has none of its own).
nlohmann::json key_value(const ExperimentKey& key, const ExperimentConfig& config);

// The range as a message says it: "[0, 1e+06]", "]0, 10]", "[the propagation period, 10]".
std::string range_text(const ExperimentKey& key);
// The table as docs/settings.md has it (`robian settings --markdown`).
std::string experiment_keys_markdown();

}  // namespace robian
