#include "plant/link/link_protocol.h"

#include <sodium.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <mutex>
#include <stdexcept>
#include <string>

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

// The schema strings: the fields in wire order. Changing a layout changes its string, hence
// its CRC, so mismatched ends reject each other's datagrams instead of misreading them.
constexpr std::string_view kSchema[] = {
    "",
    "hello v2: u32 client_id, f64 command_period_s, f64 measurement_period_s, u8 axes, u8 units, u16 "
    "reserved, u64 cookie, u8x32 padding",
    "hello_ack v2: u32 client_id, f64 measurement_period_s, f64 watchdog_hold_s, f64 watchdog_stop_s, u8 "
    "axes, u8 units, u16 state, u64 cookie, u32 flags, u32 reserved",
    "command v1: u64 seq, f64 time_s, f64 target_x, f64 target_y, f64 target_z, u32 flags, u32 reserved",
    "measurement v1: u64 seq, u64 last_applied_command, f64 board_time_s, f64 force_x, f64 force_y, f64 "
    "force_z, "
    "f64 moment_x, f64 moment_y, f64 moment_z, f64 encoder_x, f64 encoder_y, f64 encoder_z, u32 status, u32 "
    "state",
    "heartbeat v1: u64 seq, f64 time_s",
    "error v1: u32 code, u32 detail, char56 text",
};
constexpr std::size_t kPayload[] = {0, 64, 48, 48, 104, 16, 64};
constexpr std::size_t kHelloPadding = 32;
// Their CRCs, the CRC_EXTRA of each type, computed once at compile time.
constexpr std::array<std::uint32_t, 7> kSchemaCrc = {
    crc_of(kSchema[0]), crc_of(kSchema[1]), crc_of(kSchema[2]), crc_of(kSchema[3]),
    crc_of(kSchema[4]), crc_of(kSchema[5]), crc_of(kSchema[6])};

bool valid_type(std::uint8_t t) { return t >= 1 && t <= 6; }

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
  void f64x3(const std::array<double, 3>& v) {
    for (double x : v) f64(x);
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
  std::array<double, 3> f64x3() { return {f64(), f64(), f64()}; }
};

Type type_of(const Payload& p) { return static_cast<Type>(p.index() + 1); }

void write_payload(const Payload& payload, Writer& w) {
  std::visit(
      [&](const auto& m) {
        using T = std::decay_t<decltype(m)>;
        if constexpr (std::is_same_v<T, Hello>) {
          w.u32(m.client_id), w.f64(m.command_period_s), w.f64(m.measurement_period_s), w.u8(m.axes),
              w.u8(m.units), w.u16(0), w.u64(m.cookie);
          for (std::size_t i = 0; i < kHelloPadding; ++i) w.u8(0);
        } else if constexpr (std::is_same_v<T, HelloAck>) {
          w.u32(m.client_id), w.f64(m.measurement_period_s), w.f64(m.watchdog_hold_s),
              w.f64(m.watchdog_stop_s), w.u8(m.axes), w.u8(m.units),
              w.u16(static_cast<std::uint16_t>(m.state)), w.u64(m.cookie), w.u32(m.flags), w.u32(0);
        } else if constexpr (std::is_same_v<T, Command>) {
          w.u64(m.seq), w.f64(m.time_s), w.f64x3(m.target), w.u32(m.flags), w.u32(0);
        } else if constexpr (std::is_same_v<T, Measurement>) {
          w.u64(m.seq), w.u64(m.last_applied_command), w.f64(m.board_time_s), w.f64x3(m.force),
              w.f64x3(m.moment), w.f64x3(m.encoder), w.u32(m.status),
              w.u32(static_cast<std::uint32_t>(m.state));
        } else if constexpr (std::is_same_v<T, Heartbeat>) {
          w.u64(m.seq), w.f64(m.time_s);
        } else {
          w.u32(m.code), w.u32(m.detail);
          for (char c : m.text) w.u8(static_cast<std::uint8_t>(c));
        }
      },
      payload);
}

bool finite_in(double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; }
bool finite_in(const std::array<double, 3>& v, double limit) {
  for (double x : v)
    if (!finite_in(x, -limit, limit)) return false;
  return true;
}

// Reads the payload and checks its values against what any end may send.
bool read_payload(Type type, Reader& r, Payload& out) {
  switch (type) {
    case Type::kHello: {
      Hello m;
      m.client_id = r.u32(), m.command_period_s = r.f64(), m.measurement_period_s = r.f64();
      m.axes = r.u8(), m.units = r.u8();
      const std::uint16_t reserved = r.u16();
      m.cookie = r.u64();
      bool padding_zero = true;
      for (std::size_t i = 0; i < kHelloPadding; ++i) padding_zero = r.u8() == 0 && padding_zero;
      out = m;
      return finite_in(m.command_period_s, 1e-4, 1.0) && finite_in(m.measurement_period_s, 1e-4, 1.0) &&
             m.axes != 0 && (m.axes & ~kAxesXYZ) == 0 && m.units == kUnitsSI && reserved == 0 && padding_zero;
    }
    case Type::kHelloAck: {
      HelloAck m;
      m.client_id = r.u32(), m.measurement_period_s = r.f64(), m.watchdog_hold_s = r.f64();
      m.watchdog_stop_s = r.f64(), m.axes = r.u8(), m.units = r.u8();
      const std::uint16_t state = r.u16();
      m.state = static_cast<BoardState>(state);
      m.cookie = r.u64(), m.flags = r.u32();
      const std::uint32_t reserved = r.u32();
      out = m;
      return finite_in(m.measurement_period_s, 1e-4, 1.0) && finite_in(m.watchdog_hold_s, 1e-4, 60.0) &&
             finite_in(m.watchdog_stop_s, m.watchdog_hold_s, 600.0) && m.axes != 0 &&
             (m.axes & ~kAxesXYZ) == 0 && m.units == kUnitsSI && state <= 2 && m.cookie != 0 &&
             (m.flags & ~HelloAck::kOpen) == 0 && reserved == 0;
    }
    case Type::kCommand: {
      Command m;
      m.seq = r.u64(), m.time_s = r.f64(), m.target = r.f64x3(), m.flags = r.u32();
      const std::uint32_t reserved = r.u32();
      out = m;
      return m.seq != 0 && finite_in(m.time_s, 0.0, 1e9) && finite_in(m.target, 1.0) &&
             (m.flags & ~3u) == 0 && reserved == 0;
    }
    case Type::kMeasurement: {
      Measurement m;
      m.seq = r.u64(), m.last_applied_command = r.u64(), m.board_time_s = r.f64();
      m.force = r.f64x3(), m.moment = r.f64x3(), m.encoder = r.f64x3(), m.status = r.u32();
      const std::uint32_t state = r.u32();
      m.state = static_cast<BoardState>(state);
      out = m;
      return m.seq != 0 && finite_in(m.board_time_s, 0.0, 1e9) && finite_in(m.force, 1e5) &&
             finite_in(m.moment, 1e5) && finite_in(m.encoder, 1.0) && (m.status & ~0xFu) == 0 && state <= 2;
    }
    case Type::kHeartbeat: {
      Heartbeat m;
      m.seq = r.u64(), m.time_s = r.f64();
      out = m;
      return finite_in(m.time_s, 0.0, 1e9);
    }
    case Type::kError: {
      Error m;
      m.code = r.u32(), m.detail = r.u32();
      for (char& c : m.text) c = static_cast<char>(r.u8());
      out = m;
      return m.text.back() == '\0';  // NUL-terminated within its 56 bytes
    }
  }
  return false;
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

std::string_view to_string(Type type) {
  switch (type) {
    case Type::kHello:
      return "hello";
    case Type::kHelloAck:
      return "hello_ack";
    case Type::kCommand:
      return "command";
    case Type::kMeasurement:
      return "measurement";
    case Type::kHeartbeat:
      return "heartbeat";
    case Type::kError:
      return "error";
  }
  return "?";
}

std::string_view to_string(DecodeError e) {
  switch (e) {
    case DecodeError::kOk:
      return "ok";
    case DecodeError::kShort:
      return "datagram too short";
    case DecodeError::kLong:
      return "datagram too long";
    case DecodeError::kBadMagic:
      return "bad magic";
    case DecodeError::kBadVersion:
      return "unsupported version";
    case DecodeError::kBadType:
      return "unknown message type";
    case DecodeError::kBadCrc:
      return "bad CRC";
    case DecodeError::kMissingTag:
      return "authentication tag missing";
    case DecodeError::kUnexpectedTag:
      return "authentication tag without a key";
    case DecodeError::kBadTag:
      return "bad authentication tag";
    case DecodeError::kAbsurd:
      return "absurd value";
  }
  return "?";
}

std::size_t payload_size(Type type) {
  return valid_type(static_cast<std::uint8_t>(type)) ? kPayload[static_cast<int>(type)] : 0;
}

std::string_view schema(Type type) {
  return valid_type(static_cast<std::uint8_t>(type)) ? kSchema[static_cast<int>(type)] : std::string_view{};
}

Key load_key(const std::filesystem::path& path) {
  // Only a small regular file: a FIFO would block and a device such as /dev/zero never ends.
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw std::runtime_error(path.string() + ": not a regular file (the key file must be one)");
  if (std::filesystem::file_size(path, ec) > 4096 || ec)
    throw std::runtime_error(path.string() + ": a key file holds one line of 64 hexadecimal digits");
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path.string() + ": cannot open the key file");
  std::string text;
  std::getline(in, text);
  std::string rest;
  if (std::getline(in, rest) && !rest.empty())
    throw std::runtime_error(path.string() + ": a key file holds one line of 64 hexadecimal digits");
  if (text.size() != 64)
    throw std::runtime_error(path.string() + ": expected 64 hexadecimal digits (32 bytes), found " +
                             std::to_string(text.size()) + " characters");
  Key key;
  for (int i = 0; i < 32; ++i) {
    unsigned v = 0;
    for (int k = 0; k < 2; ++k) {
      const char c = text[2 * i + k];
      const int d = c >= '0' && c <= '9'   ? c - '0'
                    : c >= 'a' && c <= 'f' ? c - 'a' + 10
                    : c >= 'A' && c <= 'F' ? c - 'A' + 10
                                           : -1;
      if (d < 0)
        throw std::runtime_error(path.string() + ": '" + std::string(1, c) + "' is not a hexadecimal digit");
      v = v * 16 + static_cast<unsigned>(d);
    }
    key.bytes[i] = static_cast<std::uint8_t>(v);
  }
  return key;
}

std::size_t encode(const Message& m, const Key* key, std::span<std::uint8_t> out) {
  const Type type = type_of(m.payload);
  const std::size_t body = kHeaderSize + payload_size(type), total = body + kCrcSize + (key ? kTagSize : 0);
  if (out.size() < total) return 0;
  Writer w{out.data()};
  w.u32(kMagic), w.u8(kVersion), w.u8(static_cast<std::uint8_t>(type)), w.u16(key ? 1 : 0), w.u64(m.counter);
  write_payload(m.payload, w);
  std::uint8_t extra_bytes[4];
  Writer{extra_bytes}.u32(kSchemaCrc[static_cast<int>(type)]);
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
  Writer{extra_bytes}.u32(kSchemaCrc[static_cast<int>(type)]);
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
