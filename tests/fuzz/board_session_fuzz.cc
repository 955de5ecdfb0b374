// libFuzzer target for the board's session rules (docs/link-protocol.md, "Rules"): the input is
// a script of what strangers, spoofers, garbage, replays, the client's clock glitches and stalls
// of either end do, played against an honest client on a made-up clock
// (tests/plant/link/session_rig.h). Every invariant is checked after every board step; a broken
// one is a finding (printed, then abort()).
//
// Input: byte 0 bit 0 says whether the link has a key; then records of 6 bytes (board steps to
// wait, the event's kind, a 32-bit value); garbage takes its bytes from what follows its record.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "tests/plant/link/session_rig.h"

using robian::testing::ScriptEvent;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const bool keyed = data[0] & 1;
  std::vector<ScriptEvent> script;
  std::size_t i = 1;
  while (i + 6 <= size && script.size() < 4000) {
    script.resize(script.size() + data[i]);  // quiet steps
    ScriptEvent e;
    const unsigned kind = data[i + 1] % 16;
    e.value = std::uint64_t{data[i + 2]} | std::uint64_t{data[i + 3]} << 8 |
              std::uint64_t{data[i + 4]} << 16 | std::uint64_t{data[i + 5]} << 24;
    e.length = static_cast<std::uint32_t>(e.value >> 7);
    i += 6;
    if (kind >= ScriptEvent::kStrangerHello && kind <= ScriptEvent::kClientHold)
      e.kind = static_cast<ScriptEvent::Kind>(kind);
    if (e.kind == ScriptEvent::kBoardStall || e.kind == ScriptEvent::kClientStall)
      e.length = 20 + e.length % 700;
    if (e.kind == ScriptEvent::kGarbage) {
      const std::size_t n = std::min<std::size_t>(data[i - 1] % 200, size - i);
      e.bytes.assign(data + i, data + i + n);
      i += n;
    }
    script.push_back(std::move(e));
  }
  script.resize(script.size() + 1000);  // and a second of the client alone, after it
  const auto r = robian::testing::play(script, keyed);
  if (!r.violation.empty()) {
    std::fprintf(stderr, "board session: %s\n", r.violation.c_str());
    std::abort();
  }
  return 0;
}
