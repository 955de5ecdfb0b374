// Traces read back: what TraceWriter wrote, row for row, and every malformed trace refused naming
// the file, the line and the column.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <string>

#include "base/file_error.h"
#include "runtime/trace.h"

namespace robian {
namespace {

std::string header() { return std::string(TraceWriter::kHeader) + "\n"; }

TEST(Trace, ReadsBackWhatTheWriterWrote) {
  const auto path = std::filesystem::path(::testing::TempDir()) / "trace_roundtrip.csv";
  {
    TraceWriter w(path);
    for (int i = 0; i < 30; ++i) {
      StepSample s;
      s.time = 0.01 * i;
      s.force = {1.5 * i, -2.0, 0.25};
      s.moment = {0.1, 0.2, 0.3};
      s.output = {0.5, -0.5, 0.0};
      s.target = {0.01, 0.02, -0.03};
      s.position = {0.011, 0.019, -0.029};
      s.external = {i > 10 ? 40.0 : 0.0, 0.0, 0.0};
      s.cost = 0.125;
      s.version = static_cast<std::uint64_t>(i / 10);
      s.input = {0.1 * i, -0.2, 0.3};
      s.error = {-0.4, 0.05 * i, 0.6};
      if (i >= 20) {  // a robot with feet, the last ten rows
        s.bearing = i % 4;
        s.fallen = i == 29;
        s.cop = {0.01 * i, -0.02};
        s.margin_m = i == 28 ? -INFINITY : 0.05;  // no support: written as -1000 m
        if (i == 28) s.cop = {NAN, NAN};          // no foot bears weight: written as 0
        if (i == 28) s.bearing = 0;
      }
      w.write(s, 100.0, i < 10 ? 0 : i < 20 ? 1 : 2);
    }
    w.finish();
  }
  const Trace t = read_trace(path);
  ASSERT_EQ(t.rows.size(), 30u);
  EXPECT_TRUE(t.ends.empty());
  EXPECT_DOUBLE_EQ(t.rows[12].sample.time, 100.12);
  EXPECT_EQ(t.rows[12].stage, 1);
  EXPECT_EQ(t.rows[25].stage, 2);
  EXPECT_DOUBLE_EQ(t.rows[12].sample.force[0], 18.0);
  EXPECT_DOUBLE_EQ(t.rows[12].sample.external[0], 40.0);
  EXPECT_DOUBLE_EQ(t.rows[12].sample.position[2], -0.029);
  EXPECT_DOUBLE_EQ(t.rows[12].sample.cost, 0.125);
  EXPECT_EQ(t.rows[25].sample.version, 2u);
  EXPECT_TRUE(t.inputs);
  EXPECT_DOUBLE_EQ(t.rows[12].sample.input[0], 1.2);
  EXPECT_DOUBLE_EQ(t.rows[12].sample.error[1], 0.6);
  EXPECT_DOUBLE_EQ(t.rows[12].sample.error[2], 0.6);
  EXPECT_EQ(t.rows[12].sample.bearing, -1);  // no feet
  EXPECT_EQ(t.rows[23].sample.bearing, 3);
  EXPECT_FALSE(t.rows[23].sample.fallen);
  EXPECT_TRUE(t.rows[29].sample.fallen);
  EXPECT_DOUBLE_EQ(t.rows[23].sample.cop[0], 0.23);
  EXPECT_DOUBLE_EQ(t.rows[23].sample.margin_m, 0.05);
  EXPECT_DOUBLE_EQ(t.rows[28].sample.margin_m, -1000.0);
  EXPECT_EQ(t.rows[28].sample.bearing, 0);
  EXPECT_EQ(t.rows[28].sample.cop, (std::array<double, 2>{0.0, 0.0}));
  std::filesystem::remove(path);
}

TEST(Trace, AnOlderTraceWithoutTheInputsIsStillRead) {
  const Trace t = parse_trace(std::string(TraceWriter::kHeaderWithoutInputs) +
                                  "\n0.0100,1,1,2,3,4,5,6,0,0,0,0,0,0,0,0,0,0,0,0,0.5,3\n",
                              "old.csv");
  ASSERT_EQ(t.rows.size(), 1u);
  EXPECT_FALSE(t.inputs);
  EXPECT_EQ(t.rows[0].sample.version, 3u);
  EXPECT_EQ(t.rows[0].sample.input, (std::array<double, 3>{}));
  // Its width is the older one's: a row of the newer width is refused.
  EXPECT_THROW(parse_trace(std::string(TraceWriter::kHeaderWithoutInputs) +
                               "\n0.0100,1,1,2,3,4,5,6,0,0,0,0,0,0,0,0,0,0,0,0,0.5,3,0,0,0,0,0,0\n",
                           "old.csv"),
               FileError);
}

TEST(Trace, AnOlderTraceWithoutTheStanceIsStillRead) {
  const Trace t = parse_trace(std::string(TraceWriter::kHeaderWithoutStance) +
                                  "\n0.0100,1,1,2,3,4,5,6,0,0,0,0,0,0,0,0,0,0,0,0,0.5,3,0.5,0,0,0,0,0\n",
                              "older.csv");
  ASSERT_EQ(t.rows.size(), 1u);
  EXPECT_TRUE(t.inputs);
  EXPECT_DOUBLE_EQ(t.rows[0].sample.input[0], 0.5);
  EXPECT_EQ(t.rows[0].sample.bearing, -1);
}

TEST(Trace, APartialTraceSaysWhyItEnds) {
  const Trace t =
      parse_trace(header() +
                      "0.0100,0,1,2,3,4,5,6,0,0,0,0,0,0,0,0,0,0,0,0,0.5,0,0,0,0,0,0,0,-1,0,0,0,0\n"
                      "# interrupted: the run was stopped by a signal\n",
                  "p.csv");
  EXPECT_EQ(t.rows.size(), 1u);
  EXPECT_EQ(t.ends, "interrupted: the run was stopped by a signal");
}

TEST(Trace, EveryProblemIsNamedWithItsLineAndColumn) {
  const std::string tail = ",0,0,0,0,0,0,-1,0,0,0,0\n";  // the inputs and errors, the stance
  const std::string row = "0.0100,0,1,2,3,4,5,6,0,0,0,0,0,0,0,0,0,0,0,0,0.5,0" + tail;
  auto error = [](const std::string& text) {
    try {
      parse_trace(text, "bad.csv");
    } catch (const FileError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  auto has = [](const std::string& message, const std::string& part) {
    EXPECT_NE(message.find(part), std::string::npos) << message << "\nexpected: " << part;
    EXPECT_NE(message.find("bad.csv"), std::string::npos) << message;
  };
  has(error(""), "empty");
  has(error("time,stage,fx\n" + row), "line 1: expected the header");
  has(error(header() + "0.0100,0,1,2,abc,4,5,6,0,0,0,0,0,0,0,0,0,0,0,0,0.5,0" + tail),
      "line 2: column fz: \"abc\"");
  has(error(header() + "0.0100,0,1,2,nan,4,5,6,0,0,0,0,0,0,0,0,0,0,0,0,0.5,0" + tail), "column fz");
  has(error(header() + "0.0100,0,1,2,3\n"), "line 2: 5 columns, expected 33");
  has(error(header() + "0.0100,0,1,2,3,4,5,6,0,0,0,0,0,0,0,0,0,0,0,0,0.5,0,9" + tail),
      "34 columns, expected 33");
  has(error(header() + row + "0.0050,0,1,2,3,4,5,6,0,0,0,0,0,0,0,0,0,0,0,0,0.5,0" + tail),
      "line 3: time 0.005 s comes after");
  has(error(header() + "0.0100,5,1,2,3,4,5,6,0,0,0,0,0,0,0,0,0,0,0,0,0.5,0" + tail), "stage 5");
  has(error(header() + "0.0100,0,1,2,3,4,5,6,0,0,0,0,0,0,0,0,0,0,0,0,0.5,1.5" + tail), "version 1.5");
  has(error(header() + "0.0100,0,1,2,3,4,5,6,0,0,0,0,0,0,0,0,0,0,0,0,0.5,0,0,0,inf,0,0,0,-1,0,0,0,0\n"),
      "column in_z");
  const std::string head = "0.0100,0,1,2,3,4,5,6,0,0,0,0,0,0,0,0,0,0,0,0,0.5,0,0,0,0,0,0,0";
  has(error(header() + head + ",7,0,0,0,0\n"), "bearing 7: expected -1 (no feet) or 0 to 3");
  has(error(header() + head + ",3,2,0,0,0\n"), "fallen 2: expected 0 or 1");
  has(error(header() + head + ",1,0,nan,0,0\n"), "nan where a foot bears weight (bearing 1)");
  has(error(header() + head + ",0,1,0,inf,-1000\n"), "column cop_z");
  // An older trace's CoP of no support, "nan", reads as the 0 the writer writes now.
  const Trace lying = parse_trace(header() + head + ",0,1,nan,nan,-1000\n", "older.csv");
  EXPECT_EQ(lying.rows.at(0).sample.cop, (std::array<double, 2>{0.0, 0.0}));
  has(error(header() + row + "\n" + row), "line 3: an empty line");
  has(error(header() + "# stopped\n" + row), "rows after the line saying why it ends");
  has(error(header() + row.substr(0, row.size() - 3) + ",\n"), "column margin");
  EXPECT_THROW(read_trace("/nonexistent-dir/trace.csv"), FileError);
}

TEST(Learning, ReadsBackWhatTheWriterWrote) {
  const auto path = std::filesystem::path(::testing::TempDir()) / "learning_roundtrip.csv";
  {
    LearningWriter w(path);
    for (int i = 0; i < 12; ++i) {
      LearnSample s;
      s.time = 4.5 + 0.1 * i;
      s.iteration = static_cast<std::uint64_t>(i + 1);
      s.outcome = i < 2 ? 1u : i == 7 ? 3u : 0u;  // short history, then applied, one rejected
      s.flags = LearnSample::kLearning | (i == 5 ? LearnSample::kClipped : 0u);
      s.loss = 0.01 * i;
      s.grad_norm = 1.0 / (i + 1);
      s.eta = 0.001;
      s.step_norm = 1e-4 * i;
      s.version = static_cast<std::uint64_t>(std::max(0, i - 2));
      s.w_hidden = 1.5, s.w_output = 2.5, s.bias = 0.5;
      s.tau_min = 0.05, s.tau_mean = 0.1, s.tau_max = 0.2;
      s.guard_ratio = i < 4 ? std::nan("") : 0.5;
      s.guard_reverts = i > 9 ? 1 : 0;
      s.replay_accepted = static_cast<std::uint64_t>(i);
      s.replay_ratio = i < 3 ? std::nan("") : 0.25 * i;
      w.write(s, 0.0);
    }
    w.finish();
  }
  const std::vector<LearnSample> l = read_learning(path);
  ASSERT_EQ(l.size(), 12u);
  EXPECT_DOUBLE_EQ(l[5].time, 5.0);
  EXPECT_EQ(l[0].outcome, 1u);
  EXPECT_EQ(l[7].outcome, 3u);
  EXPECT_EQ(l[5].flags, LearnSample::kLearning | LearnSample::kClipped);
  EXPECT_DOUBLE_EQ(l[3].loss, 0.03);
  EXPECT_DOUBLE_EQ(l[3].grad_norm, 0.25);
  EXPECT_TRUE(std::isnan(l[2].guard_ratio));
  EXPECT_DOUBLE_EQ(l[6].guard_ratio, 0.5);
  EXPECT_EQ(l[11].guard_reverts, 1u);
  EXPECT_EQ(l[11].replay_accepted, 11u);
  EXPECT_EQ(l[11].version, 9u);
  EXPECT_TRUE(std::isnan(l[1].replay_ratio));
  EXPECT_DOUBLE_EQ(l[4].replay_ratio, 1.0);
  std::filesystem::remove(path);
}

TEST(Learning, EveryProblemIsNamedWithItsLineAndColumn) {
  const std::string head = std::string(LearningWriter::kHeader) + "\n";
  auto row = [](const std::string& outcome, const std::string& learning, const std::string& loss,
                const std::string& ratio) {
    return "4.6000,1," + outcome + "," + learning + ",0,0," + loss + ",1,0.001,0,1,1,1,1,0.05,0.1,0.2," +
           ratio + ",0,0,0,0,0,0,nan\n";
  };
  auto error = [](const std::string& text) {
    try {
      parse_learning(text, "bad.csv");
    } catch (const FileError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(parse_learning(head + row("applied", "1", "0.5", "nan"), "ok.csv").size(), 1u);
  EXPECT_NE(error("").find("empty"), std::string::npos);
  EXPECT_NE(error(std::string(TraceWriter::kHeader) + "\n").find("line 1: expected the header"),
            std::string::npos);
  EXPECT_NE(error(head + row("done", "1", "0.5", "1")).find("column outcome: unknown outcome \"done\""),
            std::string::npos);
  EXPECT_NE(error(head + row("applied", "2", "0.5", "1")).find("learning 2: expected 0 or 1"),
            std::string::npos);
  EXPECT_NE(error(head + row("applied", "1", "nan", "1")).find("column loss"), std::string::npos);
  EXPECT_NE(error(head + row("applied", "1", "0.5", "x")).find("column guard_ratio"), std::string::npos);
  EXPECT_NE(error(head + "4.6,1,applied\n").find("line 2: 3 columns, expected 25"), std::string::npos);
  EXPECT_NE(error(head + row("applied", "1", "0.5", "1") + "4.5" + row("applied", "1", "0.5", "1").substr(6))
                .find("line 3: time 4.5 s comes after"),
            std::string::npos);
  EXPECT_THROW(read_learning("/nonexistent-dir/learning.csv"), FileError);
}

}  // namespace
}  // namespace robian
