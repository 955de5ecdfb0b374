// The UDP protocol between the workbench and the robot's server board (paper §5, Fig. 8),
// specified in docs/link-protocol.md: fixed little-endian datagrams with a header, a payload of
// fixed size per message type, a CRC-32 that also covers the type's schema string (as MAVLink's
// CRC_EXTRA does, so that two ends built from different layouts reject each other), and an
// optional HMAC-SHA-256 tag with a pre-shared key and a monotonic counter checked against a
// replay window.
//
// encode() and decode() allocate nothing and never throw: a board's firmware or the link plant's
// real-time path can call them. decode() accepts only what the page specifies and says why
// it refused anything else.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string_view>
#include <variant>

namespace robian::link {

inline constexpr std::uint32_t kMagic = 0x31424F52;  // "ROB1" in little-endian byte order
inline constexpr std::uint8_t kVersion = 3;
inline constexpr std::size_t kHeaderSize = 16, kCrcSize = 4, kTagSize = 16;

enum class Type : std::uint8_t {
  kHello = 1,        // client -> board: asks for a session with these rates
  kHelloAck = 2,     // board -> client: the session's configuration
  kCommand = 3,      // client -> board: target positions
  kMeasurement = 4,  // board -> client: the 6-axis wrench, encoders, status
  kHeartbeat = 5,    // either way, when there is nothing else to say
  kError = 6,        // either way: a refusal, with a code and a short text
  kPush = 7,         // client -> an emulated board that takes them: the people's push on the trunk
};
std::string_view to_string(Type type);

inline constexpr std::uint8_t kAxesXYZ = 0b111;
inline constexpr std::uint8_t kUnitsSI = 0;  // m, N, N m, s

// A hello is padded to the size of the largest reply it can draw (an error), so that the board
// never sends more bytes than it received to an address that has not proved it is there.
struct Hello {
  std::uint32_t client_id = 0;          // a nonce the board echoes
  double command_period_s = 0.01;       // how often the client will command
  double measurement_period_s = 0.001;  // how often it wants measurements
  std::uint8_t axes = kAxesXYZ;
  std::uint8_t units = kUnitsSI;
  std::uint64_t cookie = 0;  // 0, or the cookie of the board's hello_ack: proves the address
};

enum class BoardState : std::uint16_t { kRunning = 0, kHold = 1, kStopped = 2 };

struct HelloAck {
  static constexpr std::uint32_t kOpen = 1;    // the session is open: measurements follow
  static constexpr std::uint32_t kPushes = 2;  // the board applies the client's push messages
  std::uint32_t client_id = 0;
  double measurement_period_s = 0.001;
  double watchdog_hold_s = 0.05;  // no valid command this long: HOLD
  double watchdog_stop_s = 0.5;   // ... and this long: safe stop
  std::uint8_t axes = kAxesXYZ;
  std::uint8_t units = kUnitsSI;
  BoardState state = BoardState::kStopped;
  std::uint64_t cookie = 0;  // what the client's next hello must carry from this address
  std::uint32_t flags = 0;   // kOpen (and kPushes), or 0: a challenge (say hello again with the cookie)
};

struct Command {
  static constexpr std::uint32_t kArm = 1;   // re-arm after HOLD or a safe stop
  static constexpr std::uint32_t kHold = 2;  // hold the masses where they are (never with kArm)
  std::uint64_t seq = 0;
  double time_s = 0.0;  // the client's clock when sent
  std::array<double, 3> target{};
  std::uint32_t flags = 0;
};

struct Measurement {
  std::uint64_t seq = 0;
  std::uint64_t last_applied_command = 0;  // seq of the command the board applies now (0: none)
  double board_time_s = 0.0;
  std::array<double, 3> force{}, moment{}, encoder{};
  // The world's vertical in the sensor frame (an inclinometer on C0): a unit vector; a board that
  // has none, or whose sensor does not turn, sends Y.
  std::array<double, 3> up{0.0, 1.0, 0.0};
  std::uint32_t status = 0;  // plant/plant.h's PlantStatus flags
  BoardState state = BoardState::kRunning;
};

struct Heartbeat {
  std::uint64_t seq = 0;
  double time_s = 0.0;
};

struct Error {
  static constexpr std::uint32_t kBusy = 1;          // another client holds the session
  static constexpr std::uint32_t kClientIdUsed = 2;  // an earlier session had this client_id
  static constexpr std::uint32_t kNotGranted = 3;    // the hello asks what the board cannot grant
  std::uint32_t code = 0;
  std::uint32_t detail = 0;
  std::array<char, 56> text{};  // NUL-padded
};

// The force the emulated people apply to the trunk (ExternalForce::Body::kTrunk) from its arrival
// until the next push: an experiment drives an emulator's pushes from its own schedule, as it does
// a simulated torso's. Only a board started to take them does (its hello_ack says kPushes).
inline constexpr double kMaxPushN = 1000.0;  // |force| per component
struct Push {
  std::uint64_t seq = 0;
  double time_s = 0.0;            // the client's clock when sent
  std::array<double, 3> force{};  // N, world frame
};

using Payload = std::variant<Hello, HelloAck, Command, Measurement, Heartbeat, Error, Push>;

struct Message {
  std::uint64_t counter = 0;  // the sender's message counter: strictly increasing, from 1
  Payload payload;
};

// Payload sizes on the wire, and the largest datagram.
std::size_t payload_size(Type type);
inline constexpr std::size_t kMaxDatagram = kHeaderSize + 128 + kCrcSize + kTagSize;

// The schema string of each type, whose CRC-32 joins the datagram's CRC (docs/link-protocol.md).
std::string_view schema(Type type);

struct Key {
  std::array<std::uint8_t, 32> bytes{};
};
// A key file holds 64 hexadecimal digits (32 bytes), optionally followed by a newline.
// Throws std::runtime_error naming the file and the problem.
Key load_key(const std::filesystem::path& path);

// Writes the datagram for `m` into `out`, tagged if `key` is given. Returns its size, or 0 if
// `out` is too small.
std::size_t encode(const Message& m, const Key* key, std::span<std::uint8_t> out);

enum class DecodeError {
  kOk,
  kShort,  // shorter than its type needs
  kLong,   // longer than its type needs
  kBadMagic,
  kBadVersion,
  kBadType,
  kBadCrc,
  kMissingTag,     // a key is expected and the datagram has none
  kUnexpectedTag,  // a tag, and no key to check it
  kBadTag,
  kAbsurd,  // well formed, but a value no board or client may send (NaN, 10 m target...)
};
std::string_view to_string(DecodeError e);

// Checks and reads one datagram. With a key, only tagged datagrams with a good tag pass;
// without one, only untagged ones. The counter is returned, not judged: see ReplayWindow.
DecodeError decode(std::span<const std::uint8_t> in, const Key* key, Message& out);

// The receiving side's counter check (as IPsec's anti-replay window): a counter passes once,
// if it is newer than any seen or within the 64 before the newest and not seen yet.
class ReplayWindow {
 public:
  bool accept(std::uint64_t counter);
  void reset() { newest_ = 0, seen_ = 0; }
  // A new session whose first message has `counter`: it and everything before it count as seen,
  // so that no datagram of an earlier session can pass under the new one.
  void start_at(std::uint64_t counter) { newest_ = counter, seen_ = ~std::uint64_t{0}; }
  std::uint64_t newest() const { return newest_; }

 private:
  std::uint64_t newest_ = 0;
  std::uint64_t seen_ = 0;  // bit i: newest_ - i was seen
};

}  // namespace robian::link
