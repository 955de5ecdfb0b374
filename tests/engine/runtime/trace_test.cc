// Traces read back: what TraceWriter wrote, row for row, and every malformed trace refused naming
// the file, the line and the column.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "engine/base/file_error.h"
#include "engine/runtime/trace.h"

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
  std::filesystem::remove(path);
}

TEST(Trace, APartialTraceSaysWhyItEnds) {
  const Trace t = parse_trace(header() +
                                  "0.0100,0,1,2,3,4,5,6,0,0,0,0,0,0,0,0,0,0,0,0,0.5,0\n"
                                  "# interrupted: the run was stopped by a signal\n",
                              "p.csv");
  EXPECT_EQ(t.rows.size(), 1u);
  EXPECT_EQ(t.ends, "interrupted: the run was stopped by a signal");
}

TEST(Trace, EveryProblemIsNamedWithItsLineAndColumn) {
  const std::string row = "0.0100,0,1,2,3,4,5,6,0,0,0,0,0,0,0,0,0,0,0,0,0.5,0\n";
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
  has(error(header() + "0.0100,0,1,2,abc,4,5,6,0,0,0,0,0,0,0,0,0,0,0,0,0.5,0\n"),
      "line 2: column fz: \"abc\"");
  has(error(header() + "0.0100,0,1,2,nan,4,5,6,0,0,0,0,0,0,0,0,0,0,0,0,0.5,0\n"), "column fz");
  has(error(header() + "0.0100,0,1,2,3\n"), "line 2: 5 columns, expected 22");
  has(error(header() + "0.0100,0,1,2,3,4,5,6,0,0,0,0,0,0,0,0,0,0,0,0,0.5,0,9\n"), "more than 22 columns");
  has(error(header() + row + "0.0050,0,1,2,3,4,5,6,0,0,0,0,0,0,0,0,0,0,0,0,0.5,0\n"),
      "line 3: time 0.005 s comes after");
  has(error(header() + "0.0100,5,1,2,3,4,5,6,0,0,0,0,0,0,0,0,0,0,0,0,0.5,0\n"), "stage 5");
  has(error(header() + "0.0100,0,1,2,3,4,5,6,0,0,0,0,0,0,0,0,0,0,0,0,0.5,1.5\n"), "version 1.5");
  has(error(header() + row + "\n" + row), "line 3: an empty line");
  has(error(header() + "# stopped\n" + row), "rows after the line saying why it ends");
  has(error(header() + row.substr(0, row.size() - 3) + ",\n"), "column version");
  EXPECT_THROW(read_trace("/nonexistent-dir/trace.csv"), FileError);
}

}  // namespace
}  // namespace robian
