// libFuzzer target: the authentication trailer's reader (rig/datagram_auth.h) on arbitrary
// bytes. Checks, beyond "never crashes, never reads out of bounds" (the sanitizers):
//   - an input that was never sealed never opens as authentic (a forged tag would be a break
//     of HMAC-SHA-512-256, not a bug the fuzzer can find: this guards the reader's logic, that
//     it checks the tag over the right bytes under the right sender's key);
//   - an input whose trailer magic is in place (the fuzzer finds it: libFuzzer traces the
//     comparison), sealed as a given sender and sequence, opens back to itself, as that sender
//     and sequence: the trailer never eats or adds a byte of the payload.
// Its own target: the HMACs cost ~1 us each, three times the decoder's whole check.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <span>
#include <vector>

#include "rig/datagram_auth.h"

namespace {

const trigait::rig::DatagramAuth& Auth() {
  static const trigait::rig::DatagramAuth auth([] {
    trigait::rig::RigKey key;
    key.bytes.fill(0x5a);
    return key;
  }());
  return auth;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);
  const trigait::rig::DatagramAuth::Opened opened = Auth().Open(bytes);
  if (opened.authentic) {
    std::fprintf(stderr, "an unsealed input authenticated\n");
    std::abort();
  }
  if (!opened.has_trailer) return 0;
  // Sealed as the sender and sequence its own first bytes name, then opened.
  const auto sender = static_cast<std::uint16_t>(size >= 2 ? data[0] | (data[1] << 8) : 0);
  const std::vector<std::uint8_t> sealed = Auth().Seal(bytes, sender, size);
  const trigait::rig::DatagramAuth::Opened back = Auth().Open(sealed);
  if (!back.authentic || !back.has_trailer || back.sender != sender || back.sequence != size ||
      !std::equal(back.payload.begin(), back.payload.end(), bytes.begin(), bytes.end())) {
    std::fprintf(stderr, "a sealed input did not open to itself\n");
    std::abort();
  }
  return 0;
}
