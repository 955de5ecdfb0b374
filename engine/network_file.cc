#include "engine/network_file.h"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "base/format.h"
#include "base/json_config.h"
#include "base/text_file.h"

namespace robian {
namespace {

using Json = nlohmann::json;

constexpr const char* kReservedKeys[] = {"format",  "version", "dt",   "activation", "inputs", "hidden",
                                         "outputs", "weights", "bias", "tau",        "state"};

bool reserved(const std::string& key) {
  for (const char* r : kReservedKeys)
    if (key == r) return true;
  return false;
}

// Reads fields of one document, naming the source in every error.
class Reader {
 public:
  explicit Reader(const std::filesystem::path& source) : source_(source) {}

  [[noreturn]] void fail(const std::string& problem) const { throw FileError(source_, problem); }

  const Json& field(const Json& root, const char* key) const {
    auto it = root.find(key);
    if (it == root.end()) fail(cat("missing field \"", key, "\""));
    return *it;
  }

  double number(const Json& v, const std::string& where) const {
    if (v.is_null()) fail(cat(where, " is null (not a finite number; NaN and infinity cannot be stored)"));
    if (!v.is_number()) fail(cat(where, " must be a number, got ", v.type_name()));
    const double x = v.get<double>();
    if (!std::isfinite(x)) fail(cat(where, " is not finite"));
    return x;
  }

  int count(const Json& root, const char* key, int minimum) const {
    const Json& v = field(root, key);
    if (!v.is_number_integer()) fail(cat("\"", key, "\" must be an integer, got ", v.dump()));
    const auto x = v.get<std::int64_t>();
    if (x < minimum || x > 1'000'000)
      fail(cat("\"", key, "\" = ", x, " is out of range (minimum ", minimum, ")"));
    return static_cast<int>(x);
  }

  const Json& array(const Json& v, const std::string& where, int expected) const {
    if (!v.is_array()) fail(cat(where, " must be an array, got ", v.type_name()));
    if (static_cast<int>(v.size()) != expected)
      fail(cat(where, " has ", v.size(), " entries, expected ", expected));
    return v;
  }

  void vector(const Json& root, const char* key, int n, Eigen::Ref<Eigen::VectorXd> out) const {
    const Json& v = array(field(root, key), cat("\"", key, "\""), n);
    for (int i = 0; i < n; ++i) out[i] = number(v[i], cat(key, "[", i, "]"));
  }

 private:
  std::filesystem::path source_;
};

std::string number_text(double x) { return Json(x).dump(); }

void write_vector(std::ostringstream& out, const Eigen::Ref<const Eigen::VectorXd>& v) {
  out << '[';
  for (Eigen::Index i = 0; i < v.size(); ++i) out << (i ? ", " : "") << number_text(v[i]);
  out << ']';
}

}  // namespace

NetworkDocument parse_network(std::string_view text, const std::filesystem::path& source) {
  Reader r(source);
  Json root;
  try {
    root = parse_json(text);
  } catch (const Json::exception& e) {  // syntax errors, and numbers beyond double's range
    r.fail(cat("not valid JSON (", e.what(), ")"));
  } catch (const std::invalid_argument& e) {  // nested too deep
    r.fail(cat("not accepted: ", e.what()));
  }
  if (!root.is_object()) r.fail(cat("the top level must be a JSON object, got ", root.type_name()));

  const Json& format = r.field(root, "format");
  if (!format.is_string() || format.get<std::string>() != kNetworkFormat)
    r.fail(cat("\"format\" must be \"", kNetworkFormat, "\", got ", format.dump()));
  const Json& version = r.field(root, "version");
  if (!version.is_number_integer()) r.fail(cat("\"version\" must be an integer, got ", version.dump()));
  if (version.get<std::int64_t>() != kNetworkFormatVersion)
    r.fail(cat("format version ", version.dump(), " is not supported (this build reads version ",
               kNetworkFormatVersion, ")"));

  NetworkDocument doc;
  doc.spec.dt = r.number(r.field(root, "dt"), "\"dt\"");
  const Json& activation = r.field(root, "activation");
  if (!activation.is_string()) r.fail(cat("\"activation\" must be a string, got ", activation.dump()));
  try {
    doc.spec.activation = parse_activation(activation.get<std::string>());
  } catch (const std::invalid_argument& e) {
    r.fail(e.what());
  }
  doc.spec.topology.inputs = r.count(root, "inputs", 0);
  doc.spec.topology.hidden = r.count(root, "hidden", 0);
  doc.spec.topology.outputs = r.count(root, "outputs", 1);
  try {
    doc.spec.validate();
  } catch (const std::invalid_argument& e) {
    r.fail(e.what());
  }

  const int n = doc.spec.size();
  Parameters p(n);
  const Json& weights = r.array(r.field(root, "weights"), cat("\"weights\" (n x n, n = ", n, ")"), n);
  auto w = p.weights();
  for (int i = 0; i < n; ++i) {
    const Json& row = r.array(weights[i], cat("weights[", i, "]"), n);
    for (int j = 0; j < n; ++j) w(i, j) = r.number(row[j], cat("weights[", i, "][", j, "]"));
  }
  r.vector(root, "bias", n, p.bias());
  r.vector(root, "tau", n, p.tau());
  try {
    validate_parameters(doc.spec, p);
  } catch (const std::invalid_argument& e) {
    r.fail(e.what());
  }
  doc.parameters = std::move(p);

  if (auto it = root.find("state"); it != root.end() && !it->is_null()) {
    Eigen::VectorXd y(n);
    r.vector(root, "state", n, y);
    doc.state = std::move(y);
  }
  for (auto it = root.begin(); it != root.end(); ++it)
    if (!reserved(it.key())) doc.metadata.emplace(it.key(), it.value().dump());
  return doc;
}

NetworkDocument load_network(const std::filesystem::path& path) {
  return parse_network(read_text_file(path), path);
}

std::string serialize_network(const NetworkDocument& doc) {
  doc.spec.validate();
  validate_parameters(doc.spec, doc.parameters);
  const int n = doc.spec.size();
  if (doc.state && (doc.state->size() != n || !doc.state->allFinite()))
    throw std::invalid_argument(cat("state must hold ", n, " finite values"));
  for (const auto& [key, value] : doc.metadata) {
    if (reserved(key))
      throw std::invalid_argument(cat("metadata key \"", key, "\" is reserved by the format"));
    if (!Json::accept(value)) throw std::invalid_argument(cat("metadata \"", key, "\" is not valid JSON"));
  }

  // Hand-laid so that each weight row is one line; numbers via the JSON library.
  std::ostringstream out;
  const Topology& t = doc.spec.topology;
  out << "{\n"
      << "  \"format\": \"" << kNetworkFormat << "\",\n"
      << "  \"version\": " << kNetworkFormatVersion << ",\n"
      << "  \"dt\": " << number_text(doc.spec.dt) << ",\n"
      << "  \"activation\": \"" << to_string(doc.spec.activation) << "\",\n"
      << "  \"inputs\": " << t.inputs << ",\n"
      << "  \"hidden\": " << t.hidden << ",\n"
      << "  \"outputs\": " << t.outputs << ",\n"
      << "  \"weights\": [\n";
  const auto w = doc.parameters.weights();
  for (int i = 0; i < n; ++i) {
    out << "    ";
    write_vector(out, w.row(i).transpose());
    out << (i + 1 < n ? ",\n" : "\n");
  }
  out << "  ],\n  \"bias\": ";
  write_vector(out, doc.parameters.bias());
  out << ",\n  \"tau\": ";
  write_vector(out, doc.parameters.tau());
  if (doc.state) {
    out << ",\n  \"state\": ";
    write_vector(out, *doc.state);
  }
  for (const auto& [key, value] : doc.metadata)
    out << ",\n  " << Json(key).dump() << ": " << Json::parse(value).dump();
  out << "\n}\n";
  return out.str();
}

void save_network(const std::filesystem::path& path, const NetworkDocument& doc) {
  const std::string text = serialize_network(doc);
  std::filesystem::path tmp = path;
  tmp += ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw FileError(path, cat("cannot open ", tmp.string(), " for writing"));
    out << text;
    out.flush();
    if (!out) {
      std::error_code ignored;
      std::filesystem::remove(tmp, ignored);
      throw FileError(path, "write error (disk full?)");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw FileError(path, cat("cannot replace the file: ", ec.message()));
  }
}

namespace {
std::string shape(const NetworkSpec& s) {
  return cat(s.topology.inputs, "-", s.topology.hidden, "-", s.topology.outputs, " ", to_string(s.activation),
             " with dt ", s.dt, " s");
}
}  // namespace

void check_network_shape(const NetworkDocument& doc, const NetworkSpec& expected,
                         const std::filesystem::path& source) {
  if (doc.spec.topology == expected.topology && doc.spec.activation == expected.activation &&
      std::abs(doc.spec.dt - expected.dt) <= 1e-12)
    return;
  throw std::invalid_argument(
      cat(source.string(), ": the network is ", shape(doc.spec), "; the experiment runs ", shape(expected)));
}

}  // namespace robian
