// libFuzzer target: the rig's datagram decoder (rig/wire_format.h, rig/ntp.h) on arbitrary bytes.
// Checks, beyond "never crashes, never reads out of bounds" (the sanitizers):
//   - a datagram Decode accepts re-encodes to the same bytes and decodes to an equal message:
//     a Measurement byte for byte (every field is read whole, doubles by their bit pattern, and
//     the decoder refuses trailing bytes; it accepts finite doubles only, so no NaN payload can
//     differ, and a -0.0 depth is written back as the same bits), an NTP packet as its first 48
//     bytes (extension fields and a MAC are read past, not kept; the first byte's three fields
//     fill it exactly);
//   - Decode takes a datagram for NTP exactly when it is not the magic and LooksLikeNtp says
//     so, and DecodeNtp then gives the same header;
//   - the NTP helpers a client and the server apply to a received packet (the kiss code, the
//     reference id's text, the verdict, the server's answer) take any header, the server answers
//     requests only, echoing their transmit time, and a received timestamp read as a time near a
//     pivot converts back exactly.
// The CRC-32 would stop almost every mutation at the checksum, so each input is decoded twice:
// as it is, and with its trailer set to the right CRC (when its header gives a length that fits),
// which takes the fuzzer on to the body's checks.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <span>
#include <variant>
#include <vector>

#include "rig/ntp.h"
#include "rig/wire_format.h"
#include "tests/fuzz/wire_checksum.h"

namespace {

using trigait::rig::DecodeResult;
using trigait::rig::Message;
using trigait::rig::NtpPacket;

// Stops the run with a message libFuzzer's crash report shows.
[[noreturn]] void Fail(const char* what) {
  std::fprintf(stderr, "wire_decode_fuzz: %s\n", what);
  std::abort();
}

// The NTP helpers on a decoded header: none may crash, and the server answers a client's
// request (mode 3) and nothing else, echoing its transmit timestamp.
void ExerciseNtpHelpers(const NtpPacket& packet) {
  (void)trigait::rig::NtpKissCode(packet);
  (void)trigait::rig::NtpReferenceIdText(packet);
  (void)trigait::rig::CheckNtpReply(packet);
  (void)trigait::rig::NtpShortSeconds(packet.root_delay);
  const std::optional<NtpPacket> reply = trigait::rig::NtpServerReply(packet, 1, 2);
  if (reply.has_value() != (packet.mode == trigait::rig::kNtpModeClient)) {
    Fail("NtpServerReply answered a packet that is not a client's, or not a client's request");
  }
  if (reply && reply->origin_timestamp != packet.transmit_timestamp) {
    Fail("NtpServerReply did not echo the request's transmit timestamp as origin");
  }
  // A timestamp read in the era nearest a pivot (2025, and 2036 beside NTP's era wrap) is
  // within 68 years (2^31 s) of it, and a time within that window converts to a timestamp that
  // reads back as the same time exactly. (The era is chosen on whole seconds, so a time 2^31 s
  // and a fraction away, exactly half an era, may land a second beyond, where the other era is
  // the nearer: 2^31 + 1 s is the bound, and the round trip is checked a second inside it.)
  constexpr trigait::core::TimeNs kPivots[] = {1'735'689'600'000'000'000,
                                               2'085'978'496'000'000'000};
  for (const trigait::core::TimeNs pivot : kPivots) {
    const trigait::core::TimeNs unix_ns =
        trigait::rig::UnixNsFromNtp(packet.transmit_timestamp, pivot);
    const trigait::core::TimeNs distance_s = (unix_ns - pivot) / trigait::core::kNsPerS;
    constexpr std::int64_t kHalfEraS = std::int64_t{1} << 31;
    if (distance_s > kHalfEraS + 1 || distance_s < -kHalfEraS - 1) {
      Fail("UnixNsFromNtp chose an era more than 68 years from its pivot");
    }
    if (distance_s >= kHalfEraS - 1 || distance_s <= -kHalfEraS + 1) continue;
    const std::uint64_t ntp = trigait::rig::NtpFromUnixNs(unix_ns);
    if (trigait::rig::UnixNsFromNtp(ntp, pivot) != unix_ns) {
      Fail("NtpFromUnixNs and UnixNsFromNtp do not round-trip a time");
    }
  }
}

// Decodes `bytes` and checks the round trip of whatever it accepts.
void CheckDecode(std::span<const std::uint8_t> bytes) {
  const DecodeResult decoded = trigait::rig::Decode(bytes);
  (void)trigait::rig::DecodeErrorName(decoded.ok() ? trigait::rig::DecodeError::kTruncated
                                                   : decoded.error());

  // NTP: taken for NTP exactly when the magic is absent and LooksLikeNtp says so.
  const bool magic =
      bytes.size() >= 4 && trigait::fuzz::LittleEndianU32(bytes, 0) == trigait::rig::kWireMagic;
  const bool looks_like_ntp = trigait::rig::LooksLikeNtp(bytes);
  const std::optional<NtpPacket> ntp = trigait::rig::DecodeNtp(bytes);
  if (ntp.has_value() != looks_like_ntp) Fail("DecodeNtp disagrees with LooksLikeNtp");
  const bool decoded_as_ntp = decoded.ok() && std::holds_alternative<NtpPacket>(decoded.message());
  if (decoded_as_ntp != (!magic && looks_like_ntp)) {
    Fail("Decode took a datagram for NTP that is not, or refused one that is");
  }
  if (!decoded.ok()) return;

  // The round trip: encode what was decoded, decode that again.
  const Message& message = decoded.message();
  const std::vector<std::uint8_t> encoded = trigait::rig::Encode(message);
  const DecodeResult again = trigait::rig::Decode(encoded);
  if (!again.ok()) Fail("a decoded message re-encodes to bytes Decode refuses");
  if (!(again.message() == message)) Fail("a decoded message decodes differently re-encoded");
  if (decoded_as_ntp) {
    // The 48-byte header again (extension fields dropped), the same fields.
    const NtpPacket& packet = std::get<NtpPacket>(message);
    if (!(packet == *ntp)) Fail("Decode and DecodeNtp give different NTP headers");
    if (encoded.size() != trigait::rig::kNtpPacketBytes ||
        !std::equal(encoded.begin(), encoded.end(), bytes.begin())) {
      Fail("an NTP packet's header re-encodes to other bytes");
    }
    ExerciseNtpHelpers(packet);
  } else if (!std::equal(encoded.begin(), encoded.end(), bytes.begin(), bytes.end())) {
    // A Measurement: every byte is significant, so the very same bytes.
    Fail("a Measurement re-encodes to other bytes");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);
  CheckDecode(bytes);
  // Again with a correct checksum, unless it was correct already (nothing new to see).
  std::vector<std::uint8_t> fixed(bytes.begin(), bytes.end());
  if (trigait::fuzz::SetWireChecksum(fixed) && !std::equal(fixed.begin(), fixed.end(), data)) {
    CheckDecode(fixed);
  }
  return 0;
}
