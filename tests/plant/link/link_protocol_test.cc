// The board link's wire format (docs/link-protocol.md): exact layout, round trips, and every
// way a datagram can be refused.
#include "plant/link/link_protocol.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <vector>

namespace robian::link {
namespace {

std::vector<std::uint8_t> wire(const Message& m, const Key* key = nullptr) {
  std::vector<std::uint8_t> out(kMaxDatagram);
  out.resize(encode(m, key, out));
  return out;
}

Command sample_command() {
  Command c;
  c.seq = 42;
  c.time_s = 1.25;
  c.target = {0.01, -0.02, 0.03};
  c.flags = Command::kArm;
  return c;
}

Key test_key(std::uint8_t seed) {
  Key k;
  for (int i = 0; i < 32; ++i) k.bytes[i] = static_cast<std::uint8_t>(seed + 7 * i);
  return k;
}

TEST(LinkProtocol, TheCommandLayoutIsTheDocumentedOne) {
  const auto d = wire(Message{0x0102030405060708ull, sample_command()});
  ASSERT_EQ(d.size(), kHeaderSize + 48 + kCrcSize);
  EXPECT_EQ(std::string(d.begin(), d.begin() + 4), "ROB1");
  EXPECT_EQ(d[4], 3);              // version
  EXPECT_EQ(d[5], 3);              // command
  EXPECT_EQ(d[6] | d[7] << 8, 0);  // untagged
  EXPECT_EQ(d[8], 0x08);           // counter, little-endian
  EXPECT_EQ(d[15], 0x01);
  EXPECT_EQ(d[16], 42);  // seq
  double target_y;
  std::memcpy(&target_y, &d[16 + 8 + 8 + 8], 8);  // IEEE 754, little-endian on this host
  EXPECT_EQ(target_y, -0.02);
}

TEST(LinkProtocol, TheHelloLayoutIsTheDocumentedOne) {
  const auto d = wire(Message{1, Hello{7, 0.01, 0.001, kAxesXYZ, kUnitsSI, 0x1122334455667788ull}});
  ASSERT_EQ(d.size(), kHeaderSize + 64 + kCrcSize);  // padded to the size of an error
  EXPECT_EQ(d[16], 7);                               // client_id
  EXPECT_EQ(d[16 + 24], 0x88);                       // cookie, little-endian, after u16 reserved
  EXPECT_EQ(d[16 + 31], 0x11);
  for (std::size_t i = 16 + 32; i < 16 + 64; ++i) EXPECT_EQ(d[i], 0) << "padding byte " << i;
}

TEST(LinkProtocol, EveryTypeRoundTripsWithAndWithoutAKey) {
  Measurement meas;
  meas.seq = 9;
  meas.last_applied_command = 8;
  meas.board_time_s = 3.5;
  meas.force = {1, 127.5, -2};
  meas.moment = {0.1, 0, -0.3};
  meas.encoder = {0.01, 0, -0.04};
  meas.up = {0.0, std::cos(0.1), -std::sin(0.1)};
  meas.status = 1;
  meas.state = BoardState::kHold;
  Error err;
  err.code = 7;
  std::strncpy(err.text.data(), "watchdog: hold", err.text.size() - 1);
  const std::vector<Payload> payloads = {Hello{77, 0.01, 0.001, kAxesXYZ, kUnitsSI, 0x0123456789ABCDEFull},
                                         HelloAck{77, 0.001, 0.05, 0.5, kAxesXYZ, kUnitsSI,
                                                  BoardState::kStopped, 0xFEDCBA98ull, HelloAck::kOpen},
                                         sample_command(),
                                         meas,
                                         Heartbeat{5, 2.0},
                                         err,
                                         Push{3, 4.5, {12.5, 0, -30}}};
  const Key key = test_key(3);
  for (const Key* k : {static_cast<const Key*>(nullptr), &key}) {
    std::uint64_t counter = 1;
    for (const Payload& p : payloads) {
      const Message m{counter++, p};
      const auto d = wire(m, k);
      ASSERT_EQ(d.size(),
                kHeaderSize + payload_size(static_cast<Type>(p.index() + 1)) + kCrcSize + (k ? kTagSize : 0));
      Message back;
      ASSERT_EQ(decode(d, k, back), DecodeError::kOk) << "type " << p.index() + 1;
      EXPECT_EQ(back.counter, m.counter);
      EXPECT_EQ(back.payload.index(), p.index());
      // Encoding what was decoded gives the same bytes.
      EXPECT_EQ(wire(back, k), d);
    }
  }
}

TEST(LinkProtocol, MalformedDatagramsAreRefusedWithTheirReason) {
  const auto good = wire(Message{1, sample_command()});
  Message out;
  auto with = [&](auto change) {
    auto d = good;
    change(d);
    return decode(d, nullptr, out);
  };
  EXPECT_EQ(decode(std::span<const std::uint8_t>(good.data(), 3), nullptr, out), DecodeError::kShort);
  EXPECT_EQ(with([](auto& d) { d.pop_back(); }), DecodeError::kShort);
  EXPECT_EQ(with([](auto& d) { d.push_back(0); }), DecodeError::kLong);
  EXPECT_EQ(with([](auto& d) { d[0] = 'X'; }), DecodeError::kBadMagic);
  EXPECT_EQ(with([](auto& d) { d[4] = 1; }), DecodeError::kBadVersion);  // version 1's layouts
  EXPECT_EQ(with([](auto& d) { d[4] = 2; }), DecodeError::kBadVersion);  // version 2's measurement
  EXPECT_EQ(with([](auto& d) { d[4] = 4; }), DecodeError::kBadVersion);
  EXPECT_EQ(with([](auto& d) { d[5] = 9; }), DecodeError::kBadType);
  EXPECT_EQ(with([](auto& d) { d[5] = 0; }), DecodeError::kBadType);
  EXPECT_EQ(with([](auto& d) { d[20] ^= 1; }), DecodeError::kBadCrc);
  // A datagram of another type's size and a consistent header still fails on its schema CRC.
  EXPECT_EQ(with([](auto& d) {
              d[5] = 5;
              d.resize(kHeaderSize + 16 + kCrcSize);
            }),
            DecodeError::kBadCrc);
  // Every single-bit flip anywhere is caught.
  for (std::size_t byte = 0; byte < good.size(); ++byte)
    for (int bit = 0; bit < 8; ++bit) {
      auto d = good;
      d[byte] ^= static_cast<std::uint8_t>(1 << bit);
      EXPECT_NE(decode(d, nullptr, out), DecodeError::kOk) << "byte " << byte << " bit " << bit;
    }
}

TEST(LinkProtocol, AbsurdValuesAreRefusedEvenWithAGoodCrc) {
  Message out;
  auto command = [](auto change) {
    Command c = sample_command();
    change(c);
    return Message{1, c};
  };
  EXPECT_EQ(decode(wire(command([](Command& c) { c.target[0] = std::nan(""); })), nullptr, out),
            DecodeError::kAbsurd);
  EXPECT_EQ(decode(wire(command([](Command& c) { c.target[2] = 2.0; })), nullptr, out), DecodeError::kAbsurd);
  EXPECT_EQ(decode(wire(command([](Command& c) { c.flags = 8; })), nullptr, out), DecodeError::kAbsurd);
  EXPECT_EQ(decode(wire(command([](Command& c) { c.seq = 0; })), nullptr, out), DecodeError::kAbsurd);
  EXPECT_EQ(decode(wire(command([](Command& c) { c.time_s = -1; })), nullptr, out), DecodeError::kAbsurd);
  EXPECT_EQ(decode(wire(Message{0, sample_command()}), nullptr, out), DecodeError::kAbsurd);  // counter 0
  EXPECT_EQ(decode(wire(Message{1, Hello{1, 0.0, 0.001, kAxesXYZ, kUnitsSI}}), nullptr, out),
            DecodeError::kAbsurd);
  EXPECT_EQ(decode(wire(Message{1, Hello{1, 0.01, 0.001, 0, kUnitsSI}}), nullptr, out), DecodeError::kAbsurd);
  EXPECT_EQ(decode(wire(Message{1, Hello{1, 0.01, 0.001, kAxesXYZ, 3}}), nullptr, out), DecodeError::kAbsurd);
  HelloAck ack;
  ack.cookie = 0;  // a challenge always carries a cookie
  EXPECT_EQ(decode(wire(Message{1, ack}), nullptr, out), DecodeError::kAbsurd);
  ack.cookie = 5, ack.flags = HelloAck::kPushes;  // pushes are granted with a session only
  EXPECT_EQ(decode(wire(Message{1, ack}), nullptr, out), DecodeError::kAbsurd);
  ack.flags = 4;
  EXPECT_EQ(decode(wire(Message{1, ack}), nullptr, out), DecodeError::kAbsurd);
  ack.flags = HelloAck::kOpen | HelloAck::kPushes;
  EXPECT_EQ(decode(wire(Message{1, ack}), nullptr, out), DecodeError::kOk);
  // A push: seq from 1, a time within the clock's range, a finite force no larger than 1 kN.
  EXPECT_EQ(decode(wire(Message{1, Push{1, 1.0, {999, -999, 0}}}), nullptr, out), DecodeError::kOk);
  for (const Push& p : {Push{0, 1.0, {}}, Push{1, -1.0, {}}, Push{1, 1.0, {1001, 0, 0}},
                        Push{1, 1.0, {0, std::nan(""), 0}}, Push{1, 1.0, {0, 0, -INFINITY}}})
    EXPECT_EQ(decode(wire(Message{1, p}), nullptr, out), DecodeError::kAbsurd)
        << p.seq << " " << p.time_s << " " << p.force[0] << " " << p.force[1] << " " << p.force[2];
  Measurement m;
  m.seq = 1;
  m.force[1] = INFINITY;
  EXPECT_EQ(decode(wire(Message{1, m}), nullptr, out), DecodeError::kAbsurd);
  // The inclinometer's vertical: a unit vector within 1 %, each component finite.
  m.force[1] = 127.5;
  EXPECT_EQ(decode(wire(Message{1, m}), nullptr, out), DecodeError::kOk);
  m.up = {0.0, std::cos(0.3), std::sin(0.3)};
  EXPECT_EQ(decode(wire(Message{1, m}), nullptr, out), DecodeError::kOk);
  m.up = {0.0, 1.008, 0.0};  // a real inclinometer's scale error, upright: within 1 %
  EXPECT_EQ(decode(wire(Message{1, m}), nullptr, out), DecodeError::kOk);
  m.up = {0.0, -1.0, 0.0};  // upside down is a vertical too
  EXPECT_EQ(decode(wire(Message{1, m}), nullptr, out), DecodeError::kOk);
  for (const std::array<double, 3>& up :
       std::initializer_list<std::array<double, 3>>{{0.0, 0.0, 0.0},
                                                    {0.0, 1.02, 0.0},
                                                    {0.0, 0.98, 0.0},
                                                    {0.0, 1.0, std::nan("")},
                                                    {0.0, -INFINITY, 0.0}}) {
    m.up = up;
    EXPECT_EQ(decode(wire(Message{1, m}), nullptr, out), DecodeError::kAbsurd)
        << up[0] << " " << up[1] << " " << up[2];
  }
  Error e;
  e.text.fill('x');  // not NUL-terminated
  EXPECT_EQ(decode(wire(Message{1, e}), nullptr, out), DecodeError::kAbsurd);
  e.text.fill('\0');
  e.text[0] = 'a', e.text[5] = 'b';  // a byte after the first NUL: not NUL-padded
  EXPECT_EQ(decode(wire(Message{1, e}), nullptr, out), DecodeError::kAbsurd);
  e.text[5] = '\0';
  EXPECT_EQ(decode(wire(Message{1, e}), nullptr, out), DecodeError::kOk);
  EXPECT_EQ(decode(wire(Message{1, Heartbeat{0, 1.0}}), nullptr, out), DecodeError::kAbsurd);  // seq 0
  EXPECT_EQ(decode(wire(Message{1, Heartbeat{1, 1.0}}), nullptr, out), DecodeError::kOk);
  EXPECT_EQ(decode(wire(command([](Command& c) { c.flags = Command::kArm | Command::kHold; })), nullptr, out),
            DecodeError::kAbsurd);  // contradictory
  EXPECT_EQ(decode(wire(command([](Command& c) { c.flags = Command::kHold; })), nullptr, out),
            DecodeError::kOk);
}

// The layouts as docs/link-protocol.md gives them: a rewrite of the field tables that changed a
// byte would change a schema's CRC and part the ends silently.
TEST(LinkProtocol, TheLayoutsAreTheDocumentedOnes) {
  EXPECT_EQ(schema(Type::kHello),
            "hello v2: u32 client_id, f64 command_period_s, f64 measurement_period_s, u8 axes, u8 units, u16 "
            "reserved, u64 cookie, u8x32 padding");
  EXPECT_EQ(
      schema(Type::kHelloAck),
      "hello_ack v2: u32 client_id, f64 measurement_period_s, f64 watchdog_hold_s, f64 watchdog_stop_s, "
      "u8 axes, u8 units, u16 state, u64 cookie, u32 flags, u32 reserved");
  EXPECT_EQ(
      schema(Type::kCommand),
      "command v1: u64 seq, f64 time_s, f64 target_x, f64 target_y, f64 target_z, u32 flags, u32 reserved");
  EXPECT_EQ(schema(Type::kMeasurement),
            "measurement v2: u64 seq, u64 last_applied_command, f64 board_time_s, f64 force_x, f64 force_y, "
            "f64 force_z, f64 moment_x, f64 moment_y, f64 moment_z, f64 encoder_x, f64 encoder_y, f64 "
            "encoder_z, f64 up_x, f64 up_y, f64 up_z, u32 status, u32 state");
  EXPECT_EQ(schema(Type::kHeartbeat), "heartbeat v1: u64 seq, f64 time_s");
  EXPECT_EQ(schema(Type::kError), "error v1: u32 code, u32 detail, char56 text");
  EXPECT_EQ(schema(Type::kPush), "push v1: u64 seq, f64 time_s, f64 force_x, f64 force_y, f64 force_z");
  const std::size_t sizes[] = {64, 48, 48, 128, 16, 64, 40};
  for (int t = 1; t <= 7; ++t) EXPECT_EQ(payload_size(static_cast<Type>(t)), sizes[t - 1]) << t;
  // A measurement's state is a u32 on the wire: one beyond the u16 of BoardState is refused,
  // not wrapped to "running".
  Measurement m;
  m.seq = 1;
  std::array<std::uint8_t, kMaxDatagram> buffer{};
  const std::size_t n = encode(Message{1, m}, nullptr, buffer);
  ASSERT_GT(n, 0u);
  buffer[kHeaderSize + 124 + 2] = 1;  // state = 65536
  // The CRC made right again, as anyone can: the body's, then the schema's CRC (its CRC_EXTRA).
  auto crc32 = [](std::uint32_t crc, const std::uint8_t* p, std::size_t len) {
    for (std::size_t i = 0; i < len; ++i) {
      crc ^= p[i];
      for (int k = 0; k < 8; ++k) crc = (crc & 1) ? 0xEDB88320u ^ (crc >> 1) : crc >> 1;
    }
    return crc;
  };
  const std::string_view text = schema(Type::kMeasurement);
  const std::uint32_t extra =
      crc32(0xFFFFFFFFu, reinterpret_cast<const std::uint8_t*>(text.data()), text.size()) ^ 0xFFFFFFFFu;
  const std::uint8_t extra_bytes[4] = {
      static_cast<std::uint8_t>(extra), static_cast<std::uint8_t>(extra >> 8),
      static_cast<std::uint8_t>(extra >> 16), static_cast<std::uint8_t>(extra >> 24)};
  const std::size_t body = kHeaderSize + payload_size(Type::kMeasurement);
  const std::uint32_t crc = crc32(crc32(0xFFFFFFFFu, buffer.data(), body), extra_bytes, 4) ^ 0xFFFFFFFFu;
  for (int i = 0; i < 4; ++i) buffer[body + i] = static_cast<std::uint8_t>(crc >> (8 * i));
  Message out;
  EXPECT_EQ(decode({buffer.data(), n}, nullptr, out), DecodeError::kAbsurd);
  buffer[kHeaderSize + 124 + 2] = 0;  // and the same bytes with state 0 pass: the CRC is right
  const std::uint32_t crc0 = crc32(crc32(0xFFFFFFFFu, buffer.data(), body), extra_bytes, 4) ^ 0xFFFFFFFFu;
  for (int i = 0; i < 4; ++i) buffer[body + i] = static_cast<std::uint8_t>(crc0 >> (8 * i));
  EXPECT_EQ(decode({buffer.data(), n}, nullptr, out), DecodeError::kOk);
}

// No amplification: whatever a board answers to a hello (hello_ack or error) is no larger than
// the hello, so a spoofed source gains nothing by sending hellos in someone else's name.
TEST(LinkProtocol, NoReplyToAHelloIsLargerThanTheHello) {
  EXPECT_LE(payload_size(Type::kHelloAck), payload_size(Type::kHello));
  EXPECT_LE(payload_size(Type::kError), payload_size(Type::kHello));
}

TEST(LinkProtocol, AuthenticationRefusesForgedAndUntaggedDatagrams) {
  const Key key = test_key(1), other = test_key(2);
  const auto tagged = wire(Message{1, sample_command()}, &key);
  const auto plain = wire(Message{1, sample_command()});
  Message out;
  EXPECT_EQ(decode(tagged, &key, out), DecodeError::kOk);
  EXPECT_EQ(decode(tagged, &other, out), DecodeError::kBadTag);
  EXPECT_EQ(decode(plain, &key, out), DecodeError::kMissingTag);
  EXPECT_EQ(decode(tagged, nullptr, out), DecodeError::kUnexpectedTag);
  auto forged = tagged;
  forged[kHeaderSize + 48 + kCrcSize + 3] ^= 0x40;  // the tag itself
  EXPECT_EQ(decode(forged, &key, out), DecodeError::kBadTag);
  // Changing the payload and fixing the CRC (anyone can) still fails on the tag.
  Command c = sample_command();
  c.target[0] = 0.07;
  auto rewritten = wire(Message{1, c}, &other);
  EXPECT_EQ(decode(rewritten, &key, out), DecodeError::kBadTag);
}

TEST(ReplayWindow, EachCounterPassesOnceAndOldOnesAreRefused) {
  ReplayWindow w;
  EXPECT_FALSE(w.accept(0));
  EXPECT_TRUE(w.accept(1));
  EXPECT_FALSE(w.accept(1));  // replayed
  EXPECT_TRUE(w.accept(5));
  EXPECT_TRUE(w.accept(3));  // late but new: reordering within the window is fine
  EXPECT_FALSE(w.accept(3));
  EXPECT_TRUE(w.accept(100));
  EXPECT_FALSE(w.accept(5));   // 95 behind: outside the window
  EXPECT_TRUE(w.accept(40));   // 60 behind, never seen
  EXPECT_FALSE(w.accept(36));  // exactly 64 behind: outside
  EXPECT_TRUE(w.accept(37));   // 63 behind
  EXPECT_EQ(w.newest(), 100u);
  // A new session from counter 500: nothing before it passes, though the window is fresh.
  w.start_at(500);
  for (std::uint64_t c : {437u, 470u, 499u, 500u}) EXPECT_FALSE(w.accept(c)) << c;
  EXPECT_TRUE(w.accept(501));
}

TEST(KeyFile, ReadsSixtyFourHexDigitsAndNamesEveryProblem) {
  const auto dir = std::filesystem::temp_directory_path() / "robian_key_test";
  std::filesystem::create_directories(dir);
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return dir / name;
  };
  const Key k = load_key(write("good.key", std::string(62, 'a') + "0F\n"));
  EXPECT_EQ(k.bytes[0], 0xAA);
  EXPECT_EQ(k.bytes[31], 0x0F);
  auto message = [&](const std::filesystem::path& p) {
    try {
      load_key(p);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message(write("short.key", "abcd")).find("64 hexadecimal digits"), std::string::npos);
  EXPECT_NE(message(write("bad.key", std::string(63, 'a') + "g")).find("'g' is not a hexadecimal digit"),
            std::string::npos);
  EXPECT_NE(message(dir / "missing.key").find("missing.key"), std::string::npos);
  EXPECT_NE(message(write("two.key", std::string(64, 'a') + "\nmore")).find("one line"), std::string::npos);
  // Empty lines after it, however many, and nothing else after them (a third line was not read).
  EXPECT_EQ(load_key(write("empty-lines.key", std::string(64, 'a') + "\n\n\n")).bytes[0], 0xAA);
  EXPECT_NE(message(write("third.key", std::string(64, 'a') + "\n\nmore\n")).find("one line"),
            std::string::npos);
  // Each way a text editor gets it wrong, said as such.
  EXPECT_NE(message(write("crlf.key", std::string(64, 'a') + "\r\n")).find("carriage return"),
            std::string::npos);
  EXPECT_NE(message(write("space.key", std::string(64, 'a') + " \n")).find("spaces"), std::string::npos);
  // Not a regular file, or too long to be a key: refused at once (a FIFO or /dev/zero would
  // block or never end).
  EXPECT_NE(message("/dev/zero").find("not a regular file"), std::string::npos);
  EXPECT_NE(message(dir).find("not a regular file"), std::string::npos);
  EXPECT_NE(message(write("long.key", std::string(5000, 'a'))).find("one line of 64"), std::string::npos);
}

// Random bytes, and random corruptions of good datagrams: decoding never crashes, and never
// accepts garbage.
TEST(LinkProtocol, RandomBytesNeverPass) {
  std::mt19937_64 rng(11);
  std::vector<std::uint8_t> d;
  Message out;
  const auto good = wire(Message{1, sample_command()});
  int accepted = 0;
  for (int i = 0; i < 200000; ++i) {
    if (i % 2 == 0) {
      d.resize(rng() % (kMaxDatagram + 8));
      for (auto& b : d) b = static_cast<std::uint8_t>(rng());
    } else {
      d = good;
      for (int k = 0; k < 1 + static_cast<int>(rng() % 4); ++k)
        d[rng() % d.size()] ^= static_cast<std::uint8_t>(1 + rng() % 255);
    }
    if (d == good) continue;  // two corruptions of one byte can cancel out
    accepted += decode(d, nullptr, out) == DecodeError::kOk;
  }
  EXPECT_EQ(accepted, 0);
}

}  // namespace
}  // namespace robian::link
