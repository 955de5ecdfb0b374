#include "plant/link/link_protocol.h"

#include <algorithm>

#include <sodium.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <mutex>
#include <stdexcept>
#include <string>

#include "base/enum_names.h"

namespace robian::link {
namespace {

// CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320), table built at compile time.
constexpr std::array<std::uint32_t, 256> make_crc_table() {
  std::array<std::uint32_t, 256> t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    t[i] = c;
  }
  return t;
}
constexpr auto kCrcTable = make_crc_table();

constexpr std::uint32_t crc_update(std::uint32_t crc, const std::uint8_t* p, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) crc = kCrcTable[(crc ^ p[i]) & 0xFF] ^ (crc >> 8);
  return crc;
}
constexpr std::uint32_t crc_of(std::string_view s) {
  std::uint32_t crc = 0xFFFFFFFFu;
  for (char ch : s) crc = kCrcTable[(crc ^ static_cast<std::uint8_t>(ch)) & 0xFF] ^ (crc >> 8);
  return crc ^ 0xFFFFFFFFu;
}

bool valid_type(std::uint8_t t) { return t >= 1 && t <= 7; }

// Little-endian writing and reading, by shifts: the same bytes on any host.
struct Writer {
  std::uint8_t* p;
  void u8(std::uint8_t v) { *p++ = v; }
  void u16(std::uint16_t v) {
    for (int i = 0; i < 2; ++i) *p++ = static_cast<std::uint8_t>(v >> (8 * i));
  }
  void u32(std::uint32_t v) {
    for (int i = 0; i < 4; ++i) *p++ = static_cast<std::uint8_t>(v >> (8 * i));
  }
  void u64(std::uint64_t v) {
    for (int i = 0; i < 8; ++i) *p++ = static_cast<std::uint8_t>(v >> (8 * i));
  }
  void f64(double v) {
    std::uint64_t u;
    std::memcpy(&u, &v, 8);
    u64(u);
  }
};
struct Reader {
  const std::uint8_t* p;
  std::uint8_t u8() { return *p++; }
  std::uint16_t u16() {
    std::uint16_t v = 0;
    for (int i = 0; i < 2; ++i) v = static_cast<std::uint16_t>(v | (std::uint16_t{*p++} << (8 * i)));
    return v;
  }
  std::uint32_t u32() {
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= std::uint32_t{*p++} << (8 * i);
    return v;
  }
  std::uint64_t u64() {
    std::uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v |= std::uint64_t{*p++} << (8 * i);
    return v;
  }
  double f64() {
    const std::uint64_t u = u64();
    double v;
    std::memcpy(&v, &u, 8);
    return v;
  }
};

// One field table per message: its fields in wire order, with their wire types and names. The
// same table is walked to write a payload, to read one, to size it and to spell its schema
// string, so a layout is written down once. Reserved fields and padding are zero on the wire;
// an enum's raw value above `max` is refused, never wrapped into the enum's range.
template <class Walk>
void fields(Walk& w, Hello& m) {
  w.u32("client_id", m.client_id), w.f64("command_period_s", m.command_period_s);
  w.f64("measurement_period_s", m.measurement_period_s), w.u8("axes", m.axes), w.u8("units", m.units);
  w.reserved16(), w.u64("cookie", m.cookie), w.padding(32);
}
template <class Walk>
void fields(Walk& w, HelloAck& m) {
  w.u32("client_id", m.client_id), w.f64("measurement_period_s", m.measurement_period_s);
  w.f64("watchdog_hold_s", m.watchdog_hold_s), w.f64("watchdog_stop_s", m.watchdog_stop_s);
  w.u8("axes", m.axes), w.u8("units", m.units), w.enum16("state", m.state, 2), w.u64("cookie", m.cookie);
  w.u32("flags", m.flags), w.reserved32();
}
template <class Walk>
void fields(Walk& w, Command& m) {
  w.u64("seq", m.seq), w.f64("time_s", m.time_s), w.f64x3("target", m.target), w.u32("flags", m.flags);
  w.reserved32();
}
template <class Walk>
void fields(Walk& w, Measurement& m) {
  w.u64("seq", m.seq), w.u64("last_applied_command", m.last_applied_command);
  w.f64("board_time_s", m.board_time_s), w.f64x3("force", m.force), w.f64x3("moment", m.moment);
  w.f64x3("encoder", m.encoder), w.f64x3("up", m.up), w.u32("status", m.status),
      w.enum32("state", m.state, 2);
}
template <class Walk>
void fields(Walk& w, Heartbeat& m) {
  w.u64("seq", m.seq), w.f64("time_s", m.time_s);
}
template <class Walk>
void fields(Walk& w, Error& m) {
  w.u32("code", m.code), w.u32("detail", m.detail), w.text("text", m.text);
}
template <class Walk>
void fields(Walk& w, Push& m) {
  w.u64("seq", m.seq), w.f64("time_s", m.time_s), w.f64x3("force", m.force);
}
// Each message's name and layout version, the first words of its schema string.
constexpr const char* kTitle[] = {
    "", "hello v2", "hello_ack v2", "command v1", "measurement v2", "heartbeat v1", "error v1", "push v1"};

struct WriteWalk {
  Writer& out;
  void u8(const char*, std::uint8_t v) { out.u8(v); }
  void u32(const char*, std::uint32_t v) { out.u32(v); }
  void u64(const char*, std::uint64_t v) { out.u64(v); }
  void f64(const char*, double v) { out.f64(v); }
  void f64x3(const char*, const std::array<double, 3>& v) {
    for (double x : v) out.f64(x);
  }
  template <class E>
  void enum16(const char*, E v, unsigned) {
    out.u16(static_cast<std::uint16_t>(v));
  }
  template <class E>
  void enum32(const char*, E v, unsigned) {
    out.u32(static_cast<std::uint32_t>(v));
  }
  void reserved16() { out.u16(0); }
  void reserved32() { out.u32(0); }
  void padding(std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) out.u8(0);
  }
  template <std::size_t N>
  void text(const char*, const std::array<char, N>& t) {
    for (char c : t) out.u8(static_cast<std::uint8_t>(c));
  }
};

struct ReadWalk {
  Reader& in;
  bool zeros = true;  // reserved fields and padding are zero, enums within their range
  void u8(const char*, std::uint8_t& v) { v = in.u8(); }
  void u32(const char*, std::uint32_t& v) { v = in.u32(); }
  void u64(const char*, std::uint64_t& v) { v = in.u64(); }
  void f64(const char*, double& v) { v = in.f64(); }
  void f64x3(const char*, std::array<double, 3>& v) {
    for (double& x : v) x = in.f64();
  }
  template <class E>
  void enum16(const char*, E& v, unsigned max) {
    const std::uint16_t raw = in.u16();
    zeros = zeros && raw <= max;
    v = static_cast<E>(raw);
  }
  template <class E>
  void enum32(const char*, E& v, unsigned max) {
    const std::uint32_t raw = in.u32();
    zeros = zeros && raw <= max;
    v = static_cast<E>(raw);
  }
  void reserved16() { zeros = in.u16() == 0 && zeros; }
  void reserved32() { zeros = in.u32() == 0 && zeros; }
  void padding(std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) zeros = in.u8() == 0 && zeros;
  }
  template <std::size_t N>
  void text(const char*, std::array<char, N>& t) {
    for (char& c : t) c = static_cast<char>(in.u8());
  }
};

// The schema string and the payload's size, from the same table.
struct SchemaWalk {
  std::string schema;  // starts with the title: "command v1:"
  std::size_t size = 0;
  void field(const std::string& type, const std::string& name, std::size_t bytes) {
    schema += (size == 0 ? " " : ", ") + type + " " + name;
    size += bytes;
  }
  template <class T>
  void u8(const char* name, T&) {
    field("u8", name, 1);
  }
  template <class T>
  void u32(const char* name, T&) {
    field("u32", name, 4);
  }
  template <class T>
  void u64(const char* name, T&) {
    field("u64", name, 8);
  }
  template <class T>
  void f64(const char* name, T&) {
    field("f64", name, 8);
  }
  template <class T>
  void f64x3(const char* name, T&) {
    for (const char* axis : {"_x", "_y", "_z"}) field("f64", std::string(name) + axis, 8);
  }
  template <class E>
  void enum16(const char* name, E&, unsigned) {
    field("u16", name, 2);
  }
  template <class E>
  void enum32(const char* name, E&, unsigned) {
    field("u32", name, 4);
  }
  void reserved16() { field("u16", "reserved", 2); }
  void reserved32() { field("u32", "reserved", 4); }
  void padding(std::size_t n) { field("u8x" + std::to_string(n), "padding", n); }
  template <std::size_t N>
  void text(const char* name, std::array<char, N>&) {
    field("char" + std::to_string(N), name, N);
  }
};

// Each type's schema string, payload size and the schema string's CRC (its CRC_EXTRA: a layout
// changed at one end only changes the CRC, so mismatched ends reject each other's datagrams
// instead of misreading them). Built once, before main.
struct Layout {
  std::string schema;
  std::size_t size = 0;
  std::uint32_t crc = 0;
};
std::array<Layout, 8> make_layouts() {
  std::array<Layout, 8> layouts{};
  Payload samples[] = {Hello{}, HelloAck{}, Command{}, Measurement{}, Heartbeat{}, Error{}, Push{}};
  for (Payload& p : samples) {
    const int t = static_cast<int>(p.index()) + 1;
    SchemaWalk walk{std::string(kTitle[t]) + ":"};
    std::visit([&](auto& m) { fields(walk, m); }, p);
    layouts[t] = {walk.schema, walk.size, crc_of(walk.schema)};
  }
  return layouts;
}
const std::array<Layout, 8> kLayouts = make_layouts();

Type type_of(const Payload& p) { return static_cast<Type>(p.index() + 1); }

bool finite_in(double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; }
bool finite_in(const std::array<double, 3>& v, double limit) {
  for (double x : v)
    if (!finite_in(x, -limit, limit)) return false;
  return true;
}

// What any end may send: the values a decoder accepts.
bool plausible(const Hello& m) {
  return finite_in(m.command_period_s, 1e-4, 1.0) && finite_in(m.measurement_period_s, 1e-4, 1.0) &&
         m.axes != 0 && (m.axes & ~kAxesXYZ) == 0 && m.units == kUnitsSI;
}
bool plausible(const HelloAck& m) {
  return finite_in(m.measurement_period_s, 1e-4, 1.0) && finite_in(m.watchdog_hold_s, 1e-4, 60.0) &&
         finite_in(m.watchdog_stop_s, m.watchdog_hold_s, 600.0) && m.axes != 0 && (m.axes & ~kAxesXYZ) == 0 &&
         m.units == kUnitsSI && m.cookie != 0 && (m.flags & ~(HelloAck::kOpen | HelloAck::kPushes)) == 0 &&
         (m.flags != HelloAck::kPushes);  // pushes are granted with a session only
}
bool plausible(const Command& m) {
  return m.seq != 0 && finite_in(m.time_s, 0.0, 1e9) && finite_in(m.target, 1.0) && (m.flags & ~3u) == 0 &&
         m.flags != (Command::kArm | Command::kHold);  // arm and hold at once: contradictory
}
bool plausible(const Measurement& m) {
  return m.seq != 0 && finite_in(m.board_time_s, 0.0, 1e9) && finite_in(m.force, 1e5) &&
         finite_in(m.moment, 1e5) && finite_in(m.encoder, 1.0) && finite_in(m.up, 1.01) &&
         std::abs(std::hypot(m.up[0], m.up[1], m.up[2]) - 1.0) <= 0.01 && (m.status & ~0x1Fu) == 0;
}
bool plausible(const Heartbeat& m) { return m.seq != 0 && finite_in(m.time_s, 0.0, 1e9); }
// No one pushes a 13 kg trunk with a kilonewton: a larger force is a broken sender.
bool plausible(const Push& m) {
  return m.seq != 0 && finite_in(m.time_s, 0.0, 1e9) && finite_in(m.force, kMaxPushN);
}
// NUL-terminated within its 56 bytes, and NUL-padded: no byte after the first NUL.
bool plausible(const Error& m) {
  const auto nul = std::find(m.text.begin(), m.text.end(), '\0');
  return nul != m.text.end() && std::all_of(nul, m.text.end(), [](char c) { return c == '\0'; });
}

void write_payload(const Payload& payload, Writer& w) {
  WriteWalk walk{w};
  std::visit(
      [&](const auto& m) {
        auto copy = m;  // the tables take their message by reference, for the reader's sake
        fields(walk, copy);
      },
      payload);
}

// Reads the payload and checks its values against what any end may send.
bool read_payload(Type type, Reader& r, Payload& out) {
  switch (type) {  // the alternative of this type, to be filled
    case Type::kHello:
      out = Hello{};
      break;
    case Type::kHelloAck:
      out = HelloAck{};
      break;
    case Type::kCommand:
      out = Command{};
      break;
    case Type::kMeasurement:
      out = Measurement{};
      break;
    case Type::kHeartbeat:
      out = Heartbeat{};
      break;
    case Type::kError:
      out = Error{};
      break;
    case Type::kPush:
      out = Push{};
      break;
  }
  ReadWalk walk{r};
  return std::visit(
      [&](auto& m) {
        fields(walk, m);
        return walk.zeros && plausible(m);
      },
      out);
}

void tag_of(const Key& key, const std::uint8_t* data, std::size_t n, std::uint8_t* tag) {
  // HMAC needs none of libsodium's random state, so its initialisation cannot fail us here;
  // it is still done once, as the library asks.
  static std::once_flag once;
  std::call_once(once, [] {
    if (sodium_init() < 0) std::abort();  // documented as impossible short of a broken system
  });
  // The keyed state (the key's inner and outer pads hashed) is kept per thread for the last key
  // used: half of an HMAC's hashing is the key's, the same for every datagram.
  struct Keyed {
    std::array<std::uint8_t, 32> key{};
    crypto_auth_hmacsha256_state state;
    bool valid = false;
  };
  thread_local Keyed keyed;
  if (!keyed.valid || keyed.key != key.bytes) {
    crypto_auth_hmacsha256_init(&keyed.state, key.bytes.data(), key.bytes.size());
    keyed.key = key.bytes;
    keyed.valid = true;
  }
  crypto_auth_hmacsha256_state state = keyed.state;
  std::uint8_t full[crypto_auth_hmacsha256_BYTES];
  crypto_auth_hmacsha256_update(&state, data, n);
  crypto_auth_hmacsha256_final(&state, full);
  std::memcpy(tag, full, kTagSize);
  sodium_memzero(&state, sizeof state);
}

}  // namespace

constexpr EnumNames<Type, 7> kTypes{"message type",
                                    {{{Type::kHello, "hello"},
                                      {Type::kHelloAck, "hello_ack"},
                                      {Type::kCommand, "command"},
                                      {Type::kMeasurement, "measurement"},
                                      {Type::kHeartbeat, "heartbeat"},
                                      {Type::kError, "error"},
                                      {Type::kPush, "push"}}}};
std::string_view to_string(Type type) { return kTypes.name(type); }

constexpr EnumNames<DecodeError, 11> kDecodeErrors{
    "decode error",
    {{{DecodeError::kOk, "ok"},
      {DecodeError::kShort, "datagram too short"},
      {DecodeError::kLong, "datagram too long"},
      {DecodeError::kBadMagic, "bad magic"},
      {DecodeError::kBadVersion, "unsupported version"},
      {DecodeError::kBadType, "unknown message type"},
      {DecodeError::kBadCrc, "bad CRC"},
      {DecodeError::kMissingTag, "authentication tag missing"},
      {DecodeError::kUnexpectedTag, "authentication tag without a key"},
      {DecodeError::kBadTag, "bad authentication tag"},
      {DecodeError::kAbsurd, "absurd value"}}}};
std::string_view to_string(DecodeError e) { return kDecodeErrors.name(e); }

std::size_t payload_size(Type type) {
  return valid_type(static_cast<std::uint8_t>(type)) ? kLayouts[static_cast<int>(type)].size : 0;
}

std::string_view schema(Type type) {
  return valid_type(static_cast<std::uint8_t>(type))
             ? std::string_view(kLayouts[static_cast<int>(type)].schema)
             : std::string_view{};
}

std::size_t encode(const Message& m, const Key* key, std::span<std::uint8_t> out) {
  const Type type = type_of(m.payload);
  const std::size_t body = kHeaderSize + payload_size(type), total = body + kCrcSize + (key ? kTagSize : 0);
  if (out.size() < total) return 0;
  Writer w{out.data()};
  w.u32(kMagic), w.u8(kVersion), w.u8(static_cast<std::uint8_t>(type)), w.u16(key ? 1 : 0), w.u64(m.counter);
  write_payload(m.payload, w);
  std::uint8_t extra_bytes[4];
  Writer{extra_bytes}.u32(kLayouts[static_cast<int>(type)].crc);
  std::uint32_t crc = crc_update(0xFFFFFFFFu, out.data(), body);
  crc = crc_update(crc, extra_bytes, 4) ^ 0xFFFFFFFFu;
  w.u32(crc);
  if (key) tag_of(*key, out.data(), body + kCrcSize, out.data() + body + kCrcSize);
  return total;
}

DecodeError decode(std::span<const std::uint8_t> in, const Key* key, Message& out) {
  if (in.size() < kHeaderSize + kCrcSize) return DecodeError::kShort;
  Reader r{in.data()};
  if (r.u32() != kMagic) return DecodeError::kBadMagic;
  if (r.u8() != kVersion) return DecodeError::kBadVersion;
  const std::uint8_t raw_type = r.u8();
  if (!valid_type(raw_type)) return DecodeError::kBadType;
  const Type type = static_cast<Type>(raw_type);
  const std::uint16_t flags = r.u16();
  if ((flags & ~1u) != 0) return DecodeError::kAbsurd;
  const bool tagged = flags & 1;
  const std::uint64_t counter = r.u64();
  const std::size_t body = kHeaderSize + payload_size(type),
                    total = body + kCrcSize + (tagged ? kTagSize : 0);
  if (in.size() < total) return DecodeError::kShort;
  if (in.size() > total) return DecodeError::kLong;
  std::uint8_t extra_bytes[4];
  Writer{extra_bytes}.u32(kLayouts[static_cast<int>(type)].crc);
  std::uint32_t crc = crc_update(0xFFFFFFFFu, in.data(), body);
  crc = crc_update(crc, extra_bytes, 4) ^ 0xFFFFFFFFu;
  Reader crc_reader{in.data() + body};
  if (crc_reader.u32() != crc) return DecodeError::kBadCrc;
  if (key && !tagged) return DecodeError::kMissingTag;
  if (!key && tagged) return DecodeError::kUnexpectedTag;
  if (key) {
    std::uint8_t expected[kTagSize];
    tag_of(*key, in.data(), body + kCrcSize, expected);
    if (sodium_memcmp(expected, in.data() + body + kCrcSize, kTagSize) != 0) return DecodeError::kBadTag;
  }
  if (counter == 0) return DecodeError::kAbsurd;
  Message m;
  m.counter = counter;
  if (!read_payload(type, r, m.payload)) return DecodeError::kAbsurd;
  out = m;
  return DecodeError::kOk;
}

bool ReplayWindow::accept(std::uint64_t counter) {
  if (counter == 0) return false;
  if (counter > newest_) {
    const std::uint64_t shift = counter - newest_;
    seen_ = shift >= 64 ? 0 : seen_ << shift;
    seen_ |= 1;
    newest_ = counter;
    return true;
  }
  const std::uint64_t age = newest_ - counter;
  if (age >= 64) return false;  // too old to tell: refused
  const std::uint64_t bit = std::uint64_t{1} << age;
  if (seen_ & bit) return false;  // replayed
  seen_ |= bit;
  return true;
}

}  // namespace robian::link
