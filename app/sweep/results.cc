#include "app/sweep/results.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <optional>
#include <sstream>

#include "app/sweep/process.h"
#include "app/sweep/sweep.h"
#include "base/format.h"
#include "base/json_config.h"
#include "base/text_file.h"

namespace robian::sweep {
namespace {

namespace fs = std::filesystem;

constexpr const char* kAxes[] = {"x", "y", "z"};
const std::vector<std::string> kModes{"paper", "sensitivity", "closed_loop"};

// The settings every row carries, whether or not an axis varies them, so that the heat map and a
// reader always find eta and W_T.
struct Effective {
  const char* column;
  std::vector<std::string> path;
};
const std::vector<Effective> kEffective{{"seed", {"seed"}},
                                        {"eta", {"learning", "eta"}},
                                        {"window", {"learning", "window"}},
                                        {"error_mode", {"error", "mode"}},
                                        {"learn_seconds", {"stages", "learn_s"}}};

const Json* at(const Json& doc, std::initializer_list<const char*> path) {
  const Json* j = &doc;
  for (const char* key : path) {
    if (!j->is_object() || !j->contains(key)) return nullptr;
    j = &(*j)[key];
  }
  return j;
}

std::string number(const Json* v) {
  if (!v || v->is_null()) return {};
  if (v->is_boolean()) return v->get<bool>() ? "true" : "false";
  if (v->is_number_integer()) return std::to_string(v->get<long long>());
  if (v->is_number()) {
    char text[32];
    std::snprintf(text, sizeof text, "%.10g", v->get<double>());
    return text;
  }
  return v->is_string() ? v->get<std::string>() : v->dump();
}

struct Row {
  std::string id;
  std::vector<std::string> settings;         // one per axis
  std::map<std::string, std::string> cells;  // every other column
  std::optional<Json> report;
  PointStatus status;
};

std::string point_state(PointState s) {
  return s == PointState::kRunning ? "pending" : std::string(to_string(s));
}

struct Stat {
  double mean = 0, min = 0, max = 0;
  std::size_t n = 0;
};
Stat stats(const std::vector<double>& v) {
  Stat s;
  s.n = v.size();
  if (v.empty()) return s;
  s.min = *std::min_element(v.begin(), v.end());
  s.max = *std::max_element(v.begin(), v.end());
  for (double x : v) s.mean += x / static_cast<double>(v.size());
  return s;
}

std::string stat_text(const Stat& s) {
  if (s.n == 0) return "-";
  char text[96];
  if (s.n == 1)
    std::snprintf(text, sizeof text, "%.1f", s.mean);
  else
    std::snprintf(text, sizeof text, "%.1f [%.1f, %.1f]", s.mean, s.min, s.max);
  return text;
}

// A finite number, or nothing (an empty cell, "true", text a damaged report put there).
std::optional<double> parse_number(const std::string& text) {
  if (text.empty()) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

// A table cell of summary.md: a | would end the cell.
std::string md_cell(std::string text) {
  for (std::size_t at = 0; (at = text.find('|', at)) != std::string::npos; at += 2) text.insert(at, 1, '\\');
  return text;
}

std::string python() {
  if (const char* p = std::getenv("ROBIAN_PYTHON"); p && *p) return p;
  std::error_code ec;
  return fs::exists("/usr/bin/python3", ec) ? "/usr/bin/python3" : "python3";
}

}  // namespace

std::string csv_field(const std::string& text) {
  if (text.find_first_of(",\"\r\n") == std::string::npos) return text;
  std::string out = "\"";
  for (char c : text) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

Collected collect(const fs::path& dir, const fs::path& figures_script) {
  const fs::path record_path = dir / "sweep.json";
  Json record;
  try {
    record = parse_json(read_text_file(record_path));
  } catch (const FileError&) {
    throw;
  } catch (const std::exception& e) {
    throw FileError(record_path, cat("not valid JSON (", e.what(), ")"));
  }
  if (!record.is_object() || record.value("format", "") != "robian-sweep-record" ||
      !record.contains("points") || !record["points"].is_array() || !record.contains("axes") ||
      !record["axes"].is_array())
    throw FileError(record_path, "not a sweep record (written by robian sweep)");
  std::vector<std::string> axes, fixed;              // fixed: the axes with a single value
  std::vector<std::pair<std::string, Json>> points;  // id, settings
  try {
    for (const auto& axis : record["axes"]) {
      axes.push_back(axis.at("name").get<std::string>());
      if (axis.at("values").size() == 1)
        fixed.push_back(axes.back() + " = " + axis["values"][0].get<std::string>());
    }
    for (const auto& p : record["points"]) {
      const std::string id = p.at("id").get<std::string>();
      if (id.empty() || id.find_first_of("/\\.") != std::string::npos)
        throw std::invalid_argument(cat("\"", id, "\" is not a point id"));
      points.emplace_back(id, p.at("settings"));
      for (const auto& axis : axes) (void)points.back().second.at(axis).get<std::string>();
    }
  } catch (const std::exception& e) {
    throw FileError(record_path, cat("not a sweep record as robian sweep writes it (", e.what(), ")"));
  }

  Collected out;
  std::vector<Row> rows;
  std::vector<std::string> modes_seen;
  for (const auto& [id, settings] : points) {
    Row row;
    row.id = id;
    for (const auto& axis : axes) row.settings.push_back(settings.at(axis).get<std::string>());
    row.status = read_point_status(dir, row.id);
    try {
      const Json experiment = parse_json(read_text_file(dir / "runs" / row.id / "experiment.json"));
      for (const auto& e : kEffective) {
        const Json* v = &experiment;
        for (const auto& key : e.path) v = v && v->is_object() && v->contains(key) ? &(*v)[key] : nullptr;
        row.cells[e.column] = number(v);
      }
      if (row.status.state == PointState::kOk)
        row.report = parse_json(read_text_file(dir / "runs" / row.id / "report.json"));
    } catch (const std::exception& e) {
      row.status.state = PointState::kPending;
      row.status.message = e.what();
    }
    ++out.points;
    if (row.status.state == PointState::kOk)
      ++out.ok;
    else if (row.status.state == PointState::kFailed)
      ++out.failed;
    else
      ++out.unfinished;
    if (row.report)
      if (const Json* modes = at(*row.report, {"modes"}); modes && modes->is_object())
        for (const auto& [m, _] : modes->items())
          if (std::find(modes_seen.begin(), modes_seen.end(), m) == modes_seen.end()) modes_seen.push_back(m);
    rows.push_back(std::move(row));
  }
  std::sort(modes_seen.begin(), modes_seen.end(), [](const std::string& a, const std::string& b) {
    auto rank = [](const std::string& m) {
      return std::find(kModes.begin(), kModes.end(), m) - kModes.begin();
    };
    return rank(a) != rank(b) ? rank(a) < rank(b) : a < b;
  });

  // The figures of each row, by column name.
  std::vector<std::string> figure_columns{"learned_mode"};
  auto per_axis = [&](const std::string& prefix) {
    for (const char* a : kAxes) figure_columns.push_back(prefix + "_" + a);
  };
  for (const char* f : {"rms", "reduction", "fraction_of_reflex", "fraction_of_reflex_long",
                        "fraction_of_oracle", "fraction_of_onset_oracle"})
    per_axis(cat("learned_", f));
  for (const auto& m : modes_seen)
    for (const char* f : {"reduction", "fraction_of_reflex"}) per_axis(cat(m, "_", f));
  for (const char* f : {"none_rms", "reflex_reduction", "reflex_long_reduction", "oracle_reduction",
                        "onset_oracle_reduction"})
    per_axis(f);
  for (const char* c : {"reflex_certified", "oracle_certified", "rejected_steps", "guard_reverts",
                        "guard_holds", "simulated_s", "run_wall_s"})
    figure_columns.push_back(c);
  for (auto& row : rows) {
    if (!row.report) continue;
    const Json& r = *row.report;
    const std::string primary = number(at(r, {"settings", "error_mode"}));
    row.cells["learned_mode"] = primary;
    for (const char* a : kAxes) {
      const std::string x = std::string("_") + a;
      if (const Json* m = at(r, {"modes"}); m && m->contains(primary)) {
        const Json& pm = (*m)[primary];
        row.cells["learned_rms" + x] = number(at(pm, {"steering", "rms_force_N", a}));
        row.cells["learned_reduction" + x] = number(at(pm, {"reduction_rms_pct", a}));
        row.cells["learned_fraction_of_reflex" + x] = number(at(pm, {"fraction_of_reflex_reduction", a}));
        row.cells["learned_fraction_of_oracle" + x] = number(at(pm, {"fraction_of_oracle_reduction", a}));
        row.cells["learned_fraction_of_reflex_long" + x] =
            number(at(pm, {"fraction_of_reflex_long_reduction", a}));
        row.cells["learned_fraction_of_onset_oracle" + x] =
            number(at(pm, {"fraction_of_onset_oracle_reduction", a}));
      }
      for (const auto& mode : modes_seen)
        if (const Json* m = at(r, {"modes"}); m && m->contains(mode)) {
          row.cells[mode + "_reduction" + x] = number(at((*m)[mode], {"reduction_rms_pct", a}));
          row.cells[mode + "_fraction_of_reflex" + x] =
              number(at((*m)[mode], {"fraction_of_reflex_reduction", a}));
        }
      row.cells["none_rms" + x] = number(at(r, {"baseline", "rms_force_N", a}));
      row.cells["reflex_reduction" + x] = number(at(r, {"reflex_reduction_rms_pct", a}));
      row.cells["oracle_reduction" + x] = number(at(r, {"oracle_reduction_rms_pct", a}));
      row.cells["reflex_long_reduction" + x] = number(at(r, {"reflex_long_reduction_rms_pct", a}));
      row.cells["onset_oracle_reduction" + x] = number(at(r, {"onset_oracle_reduction_rms_pct", a}));
    }
    row.cells["reflex_certified"] = number(at(r, {"reflex", "certified"}));
    row.cells["oracle_certified"] = number(at(r, {"oracle", "certified"}));
    row.cells["rejected_steps"] = number(at(r, {"rejected_steps"}));
    row.cells["guard_reverts"] = number(at(r, {"learning", "guard", "reverts"}));
    row.cells["guard_holds"] = number(at(r, {"learning", "guard", "holds"}));
    row.cells["simulated_s"] = number(at(r, {"speed", "simulated_s"}));
    row.cells["run_wall_s"] = number(at(r, {"speed", "total_wall_s"}));
  }

  // results.csv: the point, its settings, the figures, then how it ran.
  std::vector<std::string> header{"point"};
  header.insert(header.end(), axes.begin(), axes.end());
  std::vector<std::string> effective;
  for (const auto& e : kEffective)
    if (std::find(axes.begin(), axes.end(), e.column) == axes.end()) effective.push_back(e.column);
  header.insert(header.end(), effective.begin(), effective.end());
  header.insert(header.end(), figure_columns.begin(), figure_columns.end());
  for (const char* c : {"wall_s", "status", "exit_status", "message"}) header.push_back(c);
  std::ostringstream csv;
  for (std::size_t i = 0; i < header.size(); ++i) csv << (i ? "," : "") << csv_field(header[i]);
  csv << "\n";
  for (const auto& row : rows) {
    std::vector<std::string> fields{row.id};
    fields.insert(fields.end(), row.settings.begin(), row.settings.end());
    for (const auto& c : effective) fields.push_back(row.cells.count(c) ? row.cells.at(c) : "");
    for (const auto& c : figure_columns) fields.push_back(row.cells.count(c) ? row.cells.at(c) : "");
    const bool ran = row.status.state == PointState::kOk || row.status.state == PointState::kFailed ||
                     row.status.state == PointState::kInterrupted;
    const Json wall = row.status.wall_s;
    fields.push_back(ran ? number(&wall) : "");
    fields.push_back(point_state(row.status.state));
    fields.push_back(ran ? std::to_string(row.status.exit_status) : "");
    fields.push_back(row.status.message);
    for (std::size_t i = 0; i < fields.size(); ++i) csv << (i ? "," : "") << csv_field(fields[i]);
    csv << "\n";
  }
  write_text_file(dir / "results.csv", csv.str());

  // summary.md: per setting (the axes but the seed), over the seeds that ran.
  std::vector<std::size_t> group_axes;
  for (std::size_t a = 0; a < axes.size(); ++a)
    if (axes[a] != "seed" && record["axes"][a]["values"].size() > 1) group_axes.push_back(a);
  std::vector<std::pair<std::vector<std::string>, std::vector<const Row*>>> groups;
  for (const auto& row : rows) {
    std::vector<std::string> key;
    for (auto a : group_axes) key.push_back(row.settings[a]);
    auto it = std::find_if(groups.begin(), groups.end(), [&](const auto& g) { return g.first == key; });
    if (it == groups.end()) it = groups.insert(groups.end(), {key, {}});
    it->second.push_back(&row);
  }
  std::ostringstream md;
  md << "# Sweep summary\n\n"
     << "Grid: `" << record.value("grid_file", std::string()) << "`; experiment: `"
     << record.value("experiment", std::string()) << "`; " << record.value("created_by", std::string())
     << ".\n\n"
     << out.points << " points: " << out.ok << " ok, " << out.failed << " failed, " << out.unfinished
     << " not finished.\n\n";
  if (!fixed.empty()) {
    md << "Every point:";
    for (std::size_t i = 0; i < fixed.size(); ++i) md << (i ? ", " : " ") << fixed[i];
    md << ".\n\n";
  }
  md << "RMS force removed in the steering stage against no control, in % (mean [min, max] over the "
     << (std::find(axes.begin(), axes.end(), "seed") != axes.end() ? "seeds" : "points") << " that ran); "
     << "learned is each point's own error mode.\n\n|";
  for (auto a : group_axes) md << " " << axes[a] << " |";
  md << " ok | learned X | learned Y | learned Z | reflex X | reflex Z | oracle X | oracle Z |\n|";
  for (std::size_t i = 0; i < group_axes.size() + 8; ++i) md << "---|";
  md << "\n";
  for (const auto& group : groups) {
    const auto& [key, members] = group;
    auto column = [&](const std::string& c) {
      std::vector<double> v;
      for (const Row* row : group.second)
        if (row->report && row->cells.count(c))
          if (const auto x = parse_number(row->cells.at(c))) v.push_back(*x);
      return stat_text(stats(v));
    };
    std::size_t ok = 0;
    for (const Row* row : members) ok += row->report ? 1 : 0;
    md << "|";
    for (const auto& k : key) md << " " << md_cell(k) << " |";
    md << " " << ok << "/" << members.size() << " |";
    for (const char* c :
         {"learned_reduction_x", "learned_reduction_y", "learned_reduction_z", "reflex_reduction_x",
          "reflex_reduction_z", "oracle_reduction_x", "oracle_reduction_z"})
      md << " " << column(c) << " |";
    md << "\n";
  }
  if (out.failed > 0) {
    md << "\n## Failed points\n\n| point | settings | exit status | message |\n|---|---|---|---|\n";
    for (const auto& row : rows) {
      if (row.status.state != PointState::kFailed) continue;
      std::string settings;
      for (std::size_t a = 0; a < axes.size(); ++a)
        settings += (a ? ", " : "") + axes[a] + " = " + row.settings[a];
      md << "| " << row.id << " | " << md_cell(settings) << " | " << row.status.exit_status << " | "
         << md_cell(row.status.message) << " |\n";
    }
  }
  write_text_file(dir / "summary.md", md.str());

  // The figures, from results.csv and the reports, in a process of their own.
  fs::create_directories(dir / "figures");
  const fs::path log = dir / "figures" / "figures.log";
  int status = 127;
  try {
    status = wait_passing_signals(spawn({python(), figures_script.string(), dir.string()}, log, log));
  } catch (const std::exception& e) {
    write_text_file(log, std::string(e.what()) + "\n");
  }
  out.figures = status == 0;
  if (!out.figures) {
    const std::string last = last_line(log);
    out.figures_problem = cat("the figures were not drawn (",
                              last.empty() ? cat("exit status ", status) : last, "; see ", log.string(), ")");
  }
  return out;
}

}  // namespace robian::sweep
