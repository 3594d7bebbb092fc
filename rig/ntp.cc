#include "rig/ntp.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace trigait::rig {
namespace {

constexpr std::int64_t kNsPerS = 1'000'000'000;
constexpr std::uint64_t kTwo32 = 1ULL << 32;

void PutU32(std::uint8_t* out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out[i] = static_cast<std::uint8_t>(v >> (24 - 8 * i));
}
void PutU64(std::uint8_t* out, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out[i] = static_cast<std::uint8_t>(v >> (56 - 8 * i));
}
std::uint32_t GetU32(const std::uint8_t* in) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v = (v << 8) | in[i];
  return v;
}
// A reference id's four bytes as ASCII (a kiss code, a reference clock's name), the printable
// ones only.
std::string AsciiOf(std::uint32_t id) {
  std::string text;
  for (int shift = 24; shift >= 0; shift -= 8) {
    const char c = static_cast<char>((id >> shift) & 0xFF);
    if (c >= 0x20 && c < 0x7F) text += c;
  }
  return text;
}
std::uint64_t GetU64(const std::uint8_t* in) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v = (v << 8) | in[i];
  return v;
}

}  // namespace

std::array<std::uint8_t, kNtpPacketBytes> EncodeNtp(const NtpPacket& p) {
  std::array<std::uint8_t, kNtpPacketBytes> out{};
  out[0] =
      static_cast<std::uint8_t>(((p.leap & 0x3) << 6) | ((p.version & 0x7) << 3) | (p.mode & 0x7));
  out[1] = p.stratum;
  out[2] = static_cast<std::uint8_t>(p.poll_log2_s);
  out[3] = static_cast<std::uint8_t>(p.precision_log2_s);
  PutU32(&out[4], p.root_delay);
  PutU32(&out[8], p.root_dispersion);
  PutU32(&out[12], p.reference_id);
  PutU64(&out[16], p.reference_timestamp);
  PutU64(&out[24], p.origin_timestamp);
  PutU64(&out[32], p.receive_timestamp);
  PutU64(&out[40], p.transmit_timestamp);
  return out;
}

bool LooksLikeNtp(std::span<const std::uint8_t> bytes) {
  // 48 bytes, then extension fields and a MAC, each a multiple of 4 bytes (RFC 7822). (The
  // rig's datagrams are 54 + 36 n bytes: never that, so a damaged one is not taken for NTP.)
  if (bytes.size() < kNtpPacketBytes || (bytes.size() - kNtpPacketBytes) % 4 != 0) return false;
  const int version = (bytes[0] >> 3) & 0x7;
  const int mode = bytes[0] & 0x7;
  return (version == 3 || version == 4) && mode >= 1 && mode <= 5;
}

std::optional<NtpPacket> DecodeNtp(std::span<const std::uint8_t> bytes) {
  if (!LooksLikeNtp(bytes)) return std::nullopt;
  NtpPacket p;
  p.leap = static_cast<std::uint8_t>(bytes[0] >> 6);
  p.version = static_cast<std::uint8_t>((bytes[0] >> 3) & 0x7);
  p.mode = static_cast<std::uint8_t>(bytes[0] & 0x7);
  p.stratum = bytes[1];
  p.poll_log2_s = static_cast<std::int8_t>(bytes[2]);
  p.precision_log2_s = static_cast<std::int8_t>(bytes[3]);
  p.root_delay = GetU32(&bytes[4]);
  p.root_dispersion = GetU32(&bytes[8]);
  p.reference_id = GetU32(&bytes[12]);
  p.reference_timestamp = GetU64(&bytes[16]);
  p.origin_timestamp = GetU64(&bytes[24]);
  p.receive_timestamp = GetU64(&bytes[32]);
  p.transmit_timestamp = GetU64(&bytes[40]);
  return p;
}

std::uint64_t NtpFromUnixNs(core::TimeNs unix_ns) {
  // Whole seconds (floored, also before 1970) and the nanoseconds within the second.
  std::int64_t seconds = unix_ns / kNsPerS;
  std::int64_t ns = unix_ns % kNsPerS;
  if (ns < 0) {
    ns += kNsPerS;
    --seconds;
  }
  // fraction = round(ns 2^32 / 1e9); a carry into the seconds when it rounds up to 2^32.
  std::uint64_t fraction =
      (static_cast<std::uint64_t>(ns) * kTwo32 + static_cast<std::uint64_t>(kNsPerS / 2)) /
      static_cast<std::uint64_t>(kNsPerS);
  if (fraction >= kTwo32) {
    fraction -= kTwo32;
    ++seconds;
  }
  // The era dropped: seconds since 1900 modulo 2^32.
  const auto ntp_seconds = static_cast<std::uint32_t>(
      static_cast<std::uint64_t>(seconds + kNtpUnixEpochOffsetS) & 0xFFFFFFFFULL);
  return (static_cast<std::uint64_t>(ntp_seconds) << 32) | fraction;
}

core::TimeNs UnixNsFromNtp(std::uint64_t ntp, core::TimeNs near_unix_ns) {
  const auto ntp_seconds = static_cast<std::int64_t>(ntp >> 32);
  const std::uint64_t fraction = ntp & 0xFFFFFFFFULL;
  // The era: the one whose seconds land within 2^31 s of the pivot's.
  std::int64_t pivot_seconds = near_unix_ns / kNsPerS + kNtpUnixEpochOffsetS;
  if (near_unix_ns % kNsPerS < 0) --pivot_seconds;
  const std::int64_t era_length = static_cast<std::int64_t>(kTwo32);
  std::int64_t era = pivot_seconds >= 0 ? pivot_seconds / era_length
                                        : -((-pivot_seconds + era_length - 1) / era_length);
  std::int64_t seconds = era * era_length + ntp_seconds;
  if (seconds - pivot_seconds > era_length / 2) seconds -= era_length;
  if (pivot_seconds - seconds > era_length / 2) seconds += era_length;
  // ns = round(fraction 1e9 / 2^32).
  const auto ns = static_cast<std::int64_t>(
      (fraction * static_cast<std::uint64_t>(kNsPerS) + (kTwo32 / 2)) >> 32);
  return (seconds - kNtpUnixEpochOffsetS) * kNsPerS + ns;
}

double NtpShortSeconds(std::uint32_t value) { return static_cast<double>(value) / 65536.0; }

std::uint32_t NtpShortFromSeconds(double seconds) {
  if (!(seconds > 0.0)) return 0;
  return static_cast<std::uint32_t>(std::min(std::round(seconds * 65536.0), 4294967295.0));
}

std::string NtpKissCode(const NtpPacket& packet) {
  return packet.stratum == 0 ? AsciiOf(packet.reference_id) : "";
}

std::string NtpReferenceIdText(const NtpPacket& packet) {
  const std::uint32_t id = packet.reference_id;
  if (packet.stratum >= 2) {
    char text[32];
    std::snprintf(text, sizeof text, "%u.%u.%u.%u", id >> 24, (id >> 16) & 0xFF, (id >> 8) & 0xFF,
                  id & 0xFF);
    return text;
  }
  // (Appended, not "\"" + ... + "\"": GCC 12 warns falsely of overlapping copies there.)
  std::string quoted(1, '"');
  quoted += AsciiOf(id);
  quoted += '"';
  return quoted;
}

NtpPacket NtpClientRequest(core::TimeNs t1_ns, std::int8_t poll_log2_s) {
  NtpPacket request;
  request.leap = kNtpLeapUnsynchronized;
  request.version = kNtpVersion;
  request.mode = kNtpModeClient;
  request.poll_log2_s = poll_log2_s;
  request.precision_log2_s = -20;
  request.transmit_timestamp = NtpFromUnixNs(t1_ns);
  return request;
}

std::optional<NtpPacket> NtpServerReply(const NtpPacket& request, core::TimeNs receive_ns,
                                        core::TimeNs transmit_ns,
                                        const NtpServerIdentity& identity) {
  if (request.mode != kNtpModeClient) return std::nullopt;
  NtpPacket reply;
  reply.leap = 0;
  reply.version = request.version;
  reply.mode = kNtpModeServer;
  reply.stratum = identity.stratum;
  reply.poll_log2_s = request.poll_log2_s;
  reply.precision_log2_s = identity.precision_log2_s;
  reply.root_delay = 0;
  reply.root_dispersion = NtpShortFromSeconds(std::ldexp(1.0, identity.precision_log2_s));
  reply.reference_id = identity.reference_id;
  reply.reference_timestamp = NtpFromUnixNs(receive_ns);
  reply.origin_timestamp = request.transmit_timestamp;
  reply.receive_timestamp = NtpFromUnixNs(receive_ns);
  reply.transmit_timestamp = NtpFromUnixNs(transmit_ns);
  return reply;
}

NtpReplyVerdict CheckNtpReply(const NtpPacket& reply) {
  if (reply.mode != kNtpModeServer) return NtpReplyVerdict::kNotAServer;
  if (reply.stratum == 0) return NtpReplyVerdict::kKissOfDeath;
  if (reply.leap == kNtpLeapUnsynchronized || reply.stratum >= 16) {
    return NtpReplyVerdict::kUnsynchronized;
  }
  return NtpReplyVerdict::kUsable;
}

}  // namespace trigait::rig
