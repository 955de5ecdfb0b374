// libFuzzer target for the board link's decoder (docs/link-protocol.md). Each input is tried
// twice: as a datagram itself, and as a patch over a valid datagram of a type the first byte
// picks (so that the fuzzer reaches the payload checks past the CRC). Properties checked:
// decoding never crashes or reads out of bounds (AddressSanitizer), and whatever decodes
// re-encodes to the same bytes.
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "plant/link/link_protocol.h"

using namespace robian::link;

namespace {

void check(const std::uint8_t* data, std::size_t size, const Key* key) {
  Message m;
  if (decode({data, size}, key, m) != DecodeError::kOk) return;
  std::uint8_t again[kMaxDatagram];
  const std::size_t n = encode(m, key, again);
  if (n != size || std::memcmp(again, data, size) != 0) std::abort();  // not a faithful round trip
}

Message valid_message(std::uint8_t pick) {
  switch (pick % 6) {
    case 0:
      return {1, Hello{}};
    case 1: {
      HelloAck a;
      a.cookie = 1;
      return {1, a};
    }
    case 2: {
      Command c;
      c.seq = 1;
      return {1, c};
    }
    case 3: {
      Measurement m;
      m.seq = 1;
      return {1, m};
    }
    case 4:
      return {1, Heartbeat{1, 0.5}};
    default:
      return {1, Error{}};
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const Key key = [] {
    Key k;
    for (int i = 0; i < 32; ++i) k.bytes[i] = static_cast<std::uint8_t>(i * 13 + 1);
    return k;
  }();
  check(data, size, nullptr);
  check(data, size, &key);
  if (size == 0) return 0;
  // A valid datagram with the rest of the input XORed over it (and its length adjusted).
  const bool keyed = data[0] & 0x80;
  std::uint8_t base[kMaxDatagram + 16];
  std::size_t n = encode(valid_message(data[0]), keyed ? &key : nullptr, {base, kMaxDatagram});
  for (std::size_t i = 1; i < size && i - 1 < sizeof base; ++i) base[i - 1] ^= data[i];
  if (size > 1 && (data[1] & 0x01)) n = std::min<std::size_t>(sizeof base, n + data[1] % 8);
  check(base, n, keyed ? &key : nullptr);
  return 0;
}
