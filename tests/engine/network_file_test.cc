#include "engine/network_file.h"
#include "base/json_config.h"
#include "base/text_file.h"
#include "engine/trajectory.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "tests/engine/test_networks.h"

namespace robian {
namespace {

namespace fs = std::filesystem;

class NetworkFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("robian-netfile-" + std::to_string(::getpid()) + "-" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }

  NetworkDocument sample() {
    NetworkDocument doc;
    doc.spec = NetworkSpec{};
    doc.spec.activation = Activation::kLogistic;
    doc.parameters = initial_parameters(doc.spec, InitRanges{}, 12345);
    // Values that stress decimal round trip.
    doc.parameters.weights()(3, 7) = 0.1 + 0.2;
    doc.parameters.weights()(0, 13) = 1e-300;
    doc.parameters.bias()[8] = -2.2250738585072014e-308;
    doc.parameters.tau()[9] = 1.0 / 3.0;
    Eigen::VectorXd y = Eigen::VectorXd::LinSpaced(14, -1.0, 1.0);
    y[4] = std::nextafter(0.5, 1.0);
    doc.state = y;
    doc.metadata["seed"] = "12345";
    doc.metadata["trained"] = R"({"learn_seconds":120,"eta":0.001})";
    return doc;
  }

  // Loads text expecting failure; returns the message.
  std::string load_error(const std::string& text) {
    const fs::path p = write("bad.json", text);
    try {
      load_network(p);
    } catch (const FileError& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.rfind(p.string(), 0), 0u) << "message does not start with the file name: " << what;
      return what;
    }
    ADD_FAILURE() << "loaded a bad file:\n" << text;
    return {};
  }

  nlohmann::json sample_json() { return nlohmann::json::parse(serialize_network(sample())); }

  fs::path dir_;
};

TEST_F(NetworkFile, RoundTripIsBitExact) {
  const NetworkDocument doc = sample();
  const fs::path p = dir_ / "net.json";
  save_network(p, doc);
  const NetworkDocument back = load_network(p);
  EXPECT_EQ(back.spec, doc.spec);
  EXPECT_EQ(back.parameters, doc.parameters);  // exact equality of every double
  ASSERT_TRUE(back.state.has_value());
  EXPECT_EQ(*back.state, *doc.state);
  EXPECT_EQ(back.metadata.at("seed"), "12345");
  EXPECT_EQ(nlohmann::json::parse(back.metadata.at("trained"))["eta"], 0.001);
  // Saving what was loaded gives the same bytes.
  EXPECT_EQ(serialize_network(back), serialize_network(doc));
}

TEST_F(NetworkFile, WeightsAreIndexedFromSourceToTarget) {
  NetworkDocument doc = sample();
  doc.parameters.weights()(2, 9) = 4.25;  // from neuron 2 to neuron 9
  const nlohmann::json j = nlohmann::json::parse(serialize_network(doc));
  EXPECT_EQ(j["weights"][2][9], 4.25);
  EXPECT_EQ(j["format"], "robian-ctrnn");
  EXPECT_EQ(j["version"], 1);
  EXPECT_EQ(j["inputs"], 6);
  EXPECT_EQ(j["hidden"], 5);
  EXPECT_EQ(j["outputs"], 3);
  EXPECT_EQ(j["activation"], "logistic");
}

TEST_F(NetworkFile, StateIsOptional) {
  nlohmann::json j = sample_json();
  j.erase("state");
  const NetworkDocument doc = parse_network(j.dump(), "mem.json");
  EXPECT_FALSE(doc.state.has_value());
}

TEST_F(NetworkFile, SaveReplacesAtomicallyAndRefusesInvalid) {
  const fs::path p = dir_ / "net.json";
  save_network(p, sample());
  const std::string before = serialize_network(sample());
  NetworkDocument bad = sample();
  bad.parameters.tau()[10] = std::nan("");
  EXPECT_THROW(save_network(p, bad), std::invalid_argument);
  bad = sample();
  bad.metadata["weights"] = "1";
  EXPECT_THROW(save_network(p, bad), std::invalid_argument);
  std::ifstream in(p);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text, before);  // the old file survived
  EXPECT_FALSE(fs::exists(dir_ / "net.json.tmp"));
  EXPECT_THROW(save_network(dir_ / "no-such-dir" / "x.json", sample()), FileError);
}

TEST_F(NetworkFile, AShapeOtherThanTheExperimentsIsRefusedNamingBoth) {
  NetworkDocument doc;
  doc.spec = NetworkSpec{Topology{6, 5, 3}, Activation::kTanh, 0.01};
  EXPECT_NO_THROW(check_network_shape(doc, doc.spec, "net.json"));
  auto refused = [&](const NetworkSpec& expected) {
    try {
      check_network_shape(doc, expected, "net.json");
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(
      refused(NetworkSpec{Topology{6, 8, 3}, Activation::kTanh, 0.01}),
      "net.json: the network is 6-5-3 tanh with dt 0.01 s; the experiment runs 6-8-3 tanh with dt 0.01 s");
  EXPECT_NE(refused(NetworkSpec{Topology{6, 5, 3}, Activation::kLogistic, 0.01}), "accepted");
  EXPECT_NE(refused(NetworkSpec{Topology{6, 5, 3}, Activation::kTanh, 0.02}), "accepted");
}

TEST_F(NetworkFile, MissingFileIsNamed) {
  try {
    load_network(dir_ / "absent.json");
    FAIL();
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find("absent.json"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("cannot open"), std::string::npos);
  }
}

TEST_F(NetworkFile, MalformedAndTruncated) {
  EXPECT_NE(load_error("").find("not valid JSON"), std::string::npos);
  EXPECT_NE(load_error("{\"format\": \"robian-ctrnn\", ").find("not valid JSON"), std::string::npos);
  const std::string full = serialize_network(sample());
  EXPECT_NE(load_error(full.substr(0, full.size() / 2)).find("not valid JSON"), std::string::npos);
  EXPECT_NE(load_error("[1, 2, 3]").find("top level"), std::string::npos);
  EXPECT_NE(load_error("\x89PNG\r\n").find("not valid JSON"), std::string::npos);
}

TEST_F(NetworkFile, WrongFormatOrVersion) {
  nlohmann::json j = sample_json();
  j["format"] = "pytorch";
  EXPECT_NE(load_error(j.dump()).find("\"format\""), std::string::npos);
  j = sample_json();
  j["version"] = 2;
  EXPECT_NE(load_error(j.dump()).find("version 2 is not supported"), std::string::npos);
  j = sample_json();
  j["version"] = "1";
  EXPECT_NE(load_error(j.dump()).find("\"version\" must be an integer"), std::string::npos);
  j = sample_json();
  j.erase("tau");
  EXPECT_NE(load_error(j.dump()).find("missing field \"tau\""), std::string::npos);
  j = sample_json();
  j["activation"] = "relu";
  EXPECT_NE(load_error(j.dump()).find("relu"), std::string::npos);
}

TEST_F(NetworkFile, WrongShape) {
  nlohmann::json j = sample_json();
  j["weights"].erase(3);
  EXPECT_NE(load_error(j.dump()).find("\"weights\""), std::string::npos);
  j = sample_json();
  j["weights"][5].push_back(0.0);
  EXPECT_NE(load_error(j.dump()).find("weights[5] has 15 entries, expected 14"), std::string::npos);
  j = sample_json();
  j["bias"].erase(0);
  EXPECT_NE(load_error(j.dump()).find("\"bias\" has 13 entries"), std::string::npos);
  j = sample_json();
  j["hidden"] = 6;  // the arrays are for 14 neurons
  EXPECT_NE(load_error(j.dump()).find("expected 15"), std::string::npos);
  j = sample_json();
  j["outputs"] = 0;
  EXPECT_NE(load_error(j.dump()).find("\"outputs\""), std::string::npos);
  j = sample_json();
  j["inputs"] = 2.5;
  EXPECT_NE(load_error(j.dump()).find("\"inputs\" must be an integer"), std::string::npos);
  j = sample_json();
  j["state"] = {1, 2};
  EXPECT_NE(load_error(j.dump()).find("\"state\" has 2 entries"), std::string::npos);
  j = sample_json();
  j["weights"][1][2] = "0.5";
  EXPECT_NE(load_error(j.dump()).find("weights[1][2] must be a number"), std::string::npos);
}

TEST_F(NetworkFile, NonFiniteValues) {
  // JSON has no NaN; serialisers write null for it, and huge literals overflow to infinity.
  nlohmann::json j = sample_json();
  j["weights"][4][10] = nullptr;
  EXPECT_NE(load_error(j.dump()).find("weights[4][10] is null"), std::string::npos);
  std::string text = sample_json().dump();
  const std::string key = "\"dt\":0.01";
  ASSERT_NE(text.find(key), std::string::npos);
  text.replace(text.find(key), key.size(), "\"dt\":1e999");
  const std::string message = load_error(text);
  EXPECT_NE(message.find("1e999"), std::string::npos) << message;  // the overflowing literal is named
  j = sample_json();
  j["tau"][7] = 0.001;  // below dt
  EXPECT_NE(load_error(j.dump()).find("tau[7]"), std::string::npos);
  j = sample_json();
  j["dt"] = -0.01;
  EXPECT_NE(load_error(j.dump()).find("dt"), std::string::npos);
}

}  // namespace
}  // namespace robian

namespace robian {
namespace {

// Deeply nested JSON is refused at parse time, with the file named, for every format: walking
// it later (printing it in an error message, storing metadata) would exhaust the stack.
TEST(JsonDepth, DeeplyNestedDocumentsAreRefusedWithTheFileNamed) {
  const std::string deep = "{\"format\": " + std::string(100000, '[') + std::string(100000, ']') + "}";
  try {
    parse_network(deep, "deep.json");
    ADD_FAILURE() << "accepted";
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find("deep.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("nested deeper than 64 levels"), std::string::npos) << e.what();
  }
  const auto path = std::filesystem::temp_directory_path() / "robian-deep-config.json";
  std::ofstream(path) << deep;
  try {
    ConfigReader::load(path);
    ADD_FAILURE() << "accepted";
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find("robian-deep-config.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("nested deeper than 64 levels"), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
  // A key given twice in one object (at any depth) is refused; the same key in two objects is not.
  try {
    parse_json(R"({"a": {"b": 1, "c": 2, "b": 3}})");
    ADD_FAILURE() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("key \"b\" given twice"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(parse_json(R"({"a": {"b": 1}, "c": {"b": 2}, "d": [{"b": 1}, {"b": 2}]})"));
  // 64 levels are fine.
  EXPECT_NO_THROW(parse_json(std::string(63, '[') + std::string(63, ']')));
  EXPECT_THROW(parse_json(std::string(65, '[') + std::string(65, ']')), std::invalid_argument);
}

// Every file a parser reads is a regular file of bounded size: a FIFO would block, /dev/zero
// never ends, a directory is not a file; each is a FileError naming the file, at once.
TEST(TextFiles, OnlyBoundedRegularFilesAreRead) {
  auto problem = [](const std::filesystem::path& path, std::size_t limit = kMaxTextFileBytes) {
    try {
      read_text_file(path, limit);
    } catch (const FileError& e) {
      return std::string(e.what());
    }
    return std::string("(read)");
  };
  EXPECT_NE(problem("/dev/zero").find("/dev/zero: not a regular file"), std::string::npos);
  const auto dir = std::filesystem::temp_directory_path() / "robian-text-files";
  std::filesystem::create_directories(dir);
  EXPECT_NE(problem(dir).find("not a regular file"), std::string::npos);
  const auto fifo = dir / "fifo";
  std::filesystem::remove(fifo);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_NE(problem(fifo).find("not a regular file"), std::string::npos);  // returns, does not block
  EXPECT_NE(problem(dir / "missing.json").find("no such file"), std::string::npos);
  const auto small = dir / "small.json";
  std::ofstream(small) << "0123456789";
  EXPECT_EQ(read_text_file(small), "0123456789");
  EXPECT_NE(problem(small, 9).find("10 bytes: larger than the limit of 9 bytes"), std::string::npos);
  EXPECT_EQ(read_text_file(small, 10), "0123456789");
  // The parsers go through it.
  EXPECT_THROW(load_network("/dev/zero"), FileError);
  EXPECT_THROW(ConfigReader::load(fifo), FileError);
  EXPECT_THROW(load_trajectory_csv(dir, 1, 1), FileError);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace robian
