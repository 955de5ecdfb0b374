// The key table (runtime/experiment_keys.h) and the experiment file's reader agree: every
// number's range is the one the reader refuses outside of, naming the key; a plain key is read
// into its field and takes its field's default when absent; an object accepts exactly the
// table's keys; every key's value reads back as itself; docs/settings.md is the table.
#include "runtime/experiment_keys.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "base/format.h"
#include "runtime/experiment_config.h"

namespace robian {
namespace {

// The file with the most keys in use: closed loop, push estimate, replay, every guard.
ExperimentConfig biped() { return load_experiment(ROBIAN_RESOURCES "/experiments/biped.json"); }

std::string refusal(const ExperimentConfig& base, const Settings& settings) {
  try {
    with_settings(base, settings);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(accepted)";
}

bool ranged(const ExperimentKey& k) { return k.kind == KeyKind::kNumber || k.kind == KeyKind::kInteger; }

// What the reader must read the key for: a key another one switches on.
Settings with_its_switch(const ExperimentKey& k, nlohmann::json value) {
  Settings s{{std::string(k.path), std::move(value)}};
  if (k.path == "network.init.gain") s.emplace_back("network.init.rule", "scaled");
  return s;
}

TEST(ExperimentKeys, EveryNumberOutsideItsRangeIsRefusedNamingItsKey) {
  const ExperimentConfig base = biped();
  const double period = base.schedule.propagation_period_s();
  int checked = 0;
  for (const ExperimentKey& k : experiment_keys()) {
    if (!ranged(k)) continue;
    const std::string named = cat(": ", k.path, ": ");
    const double above = k.kind == KeyKind::kInteger ? k.hi + 1 : k.hi + std::max(1.0, std::abs(k.hi));
    EXPECT_NE(refusal(base, with_its_switch(k, above)).find(named), std::string::npos)
        << k.path << " = " << above << ": " << refusal(base, with_its_switch(k, above));
    const double lower = k.lower(period);
    const double below = k.open_lo                     ? lower
                         : k.kind == KeyKind::kInteger ? lower - 1
                                                       : lower - std::max(0.5 * std::abs(lower), 1e-3);
    EXPECT_NE(refusal(base, with_its_switch(k, below)).find(named), std::string::npos)
        << k.path << " = " << below << ": " << refusal(base, with_its_switch(k, below));
    ++checked;
  }
  EXPECT_GE(checked, 50);
}

bool has(const nlohmann::json& document, std::string_view path) {
  const nlohmann::json* at = &document;
  for (std::size_t start = 0;;) {
    const std::size_t dot = path.find('.', start);
    const std::string key(path.substr(start, dot == std::string_view::npos ? dot : dot - start));
    if (!at->is_object() || !at->contains(key)) return false;
    at = &(*at)[key];
    if (dot == std::string_view::npos) return true;
    start = dot + 1;
  }
}

TEST(ExperimentKeys, APlainKeyIsReadIntoItsFieldAndAnAbsentOneIsItsDefault) {
  const ExperimentConfig base = biped();
  const ExperimentConfig paper = load_experiment(ROBIAN_RESOURCES "/experiments/paper.json");
  int plain = 0;
  for (const ExperimentKey& k : experiment_keys()) {
    if (!k.plain) continue;
    ++plain;
    const double d = k.plain_default();
    EXPECT_TRUE(d >= k.lower(base.schedule.propagation_period_s()) && d <= k.hi) << k.path;
    const double v = d + std::min((k.hi - d) * 1e-3, 0.01);  // inside, and not the default
    const ExperimentConfig set = with_settings(base, {{std::string(k.path), v}});
    EXPECT_EQ(key_value(k, set), nlohmann::json(v)) << k.path;
    // Where paper.json does not have it, its field's default.
    if (!has(paper.document, k.path)) {
      EXPECT_EQ(key_value(k, paper), nlohmann::json(d)) << k.path;
    }
  }
  EXPECT_GE(plain, 12);
}

TEST(ExperimentKeys, AnObjectTakesExactlyTheTablesKeys) {
  const ExperimentConfig base = biped();
  const std::string message = refusal(base, {{"learning.guard.trip_flor_N", 1.0}});
  std::string expected;
  for (std::string_view leaf : experiment_key_children("learning.guard"))
    expected += (expected.empty() ? "" : ", ") + std::string(leaf);
  EXPECT_NE(message.find("learning.guard.trip_flor_N: unknown key (expected one of: " + expected + ")"),
            std::string::npos)
      << message;
  EXPECT_NE(expected.find("trip_floor_N"), std::string::npos);
  // Every key of every object in the table is one the reader accepts: the shipped files use
  // most, and the round trip below writes every one.
  for (const ExperimentKey& k : experiment_keys())
    if (!k.parent().empty()) {
      EXPECT_NE(find_experiment_key(k.parent()), nullptr) << k.path << ": no parent";
    }
}

// The workbench shows key_value and writes it back: a config's every value, written into its
// own document, reads back the same.
TEST(ExperimentKeys, EveryKeysValueReadsBackAsItself) {
  for (const char* file : {"biped.json", "paper.json", "improved.json"}) {
    const ExperimentConfig base =
        load_experiment(std::filesystem::path(ROBIAN_RESOURCES) / "experiments" / file);
    for (const ExperimentKey& k : experiment_keys()) {
      const nlohmann::json v = key_value(k, base);
      if (v.is_null() || k.kind == KeyKind::kObject) continue;
      // A switched-off replay has its defaults as values: only its switch reads back.
      if (!base.controller.replay && k.parent() == "learning.replay" && k.leaf() != "enabled") continue;
      // A key of an object written whole (learning.learn's three) reads back with it.
      if (const ExperimentKey* parent = find_experiment_key(k.parent()); parent && parent->value) continue;
      ExperimentConfig again;
      ASSERT_NO_THROW(again = with_settings(base, {{std::string(k.path), v}}))
          << file << ": " << k.path << " = " << v;
      EXPECT_EQ(key_value(k, again), v) << file << ": " << k.path;
    }
  }
}

TEST(ExperimentKeys, TheTripFloorIsOneOfThemFromTheFileToTheController) {
  const ExperimentConfig base = biped();
  EXPECT_DOUBLE_EQ(base.controller.trip_floor_N, 0.5);
  const ExperimentConfig set = with_settings(base, {{"learning.guard.trip_floor_N", 2.5}});
  EXPECT_DOUBLE_EQ(set.controller.trip_floor_N, 2.5);
  EXPECT_DOUBLE_EQ(controller_config(set, ErrorMode::kClosedLoop).trip_floor_N, 2.5);
  EXPECT_NE(refusal(base, {{"learning.guard.trip_floor_N", 0.0}}).find("learning.guard.trip_floor_N: 0: "),
            std::string::npos);
  EXPECT_NE(refusal(base, {{"learning.guard.trip_floor_N", "high"}}).find("learning.guard.trip_floor_N"),
            std::string::npos);
}

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// docs/settings.md is the key table: `robian settings --markdown` makes it, and here they are
// compared, so that neither changes alone.
TEST(ExperimentKeys, DocsSettingsIsTheTable) {
  const std::string docs = slurp(std::filesystem::path(ROBIAN_RESOURCES) / ".." / "docs" / "settings.md");
  EXPECT_NE(docs.find(experiment_keys_markdown()), std::string::npos)
      << "docs/settings.md is not the key table: remake it with robian settings --markdown";
}

}  // namespace
}  // namespace robian
