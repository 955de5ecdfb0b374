// libFuzzer target for network files (docs/network-format.md): parse_network, and for what
// parses, save and parse again: the second file must say the same as the first.
#include <cstdlib>

#include "engine/network_file.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  robian::NetworkDocument doc;
  if (robian::fuzz::refuses_cleanly([&] { doc = robian::parse_network(text, "fuzz-network.json"); },
                                    "fuzz-network.json"))
    return 0;
  const std::string once = robian::serialize_network(doc);
  const std::string twice = robian::serialize_network(robian::parse_network(once, "again.json"));
  if (once != twice) std::abort();  // not a faithful round trip
  return 0;
}
