#pragma once
// NTPv4 packets (RFC 5905, section 7.3), byte for byte, big-endian:
//   offset 0  LI (2 bits) | VN (3 bits) | Mode (3 bits)
//          1  stratum u8      2  poll i8 (log2 s)     3  precision i8 (log2 s)
//          4  root delay      8  root dispersion      (both 16.16 fixed point, seconds)
//         12  reference id (stratum 0: a kiss code in ASCII; 1: a reference clock's name;
//             2-15: the upstream server's IPv4 address)
//         16  reference timestamp   24 origin   32 receive   40 transmit
//             (each 32.32 fixed point: seconds since 1900-01-01 00:00 UTC, era-relative)
//   48 bytes; extension fields and a MAC may follow (read past, not interpreted).
// The rig's clock sync speaks this: the client sends mode 3 (client) with its send time in the
// transmit timestamp, the server answers mode 4 (server) with that echoed as the origin, and the
// request's arrival and the answer's departure as receive and transmit. A rig clock's TimeNs is
// read as nanoseconds since the Unix epoch (1970), as the realtime clock counts.
#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include "core/time.h"

namespace trigait::rig {

inline constexpr std::size_t kNtpPacketBytes = 48;
inline constexpr std::uint8_t kNtpVersion = 4;
inline constexpr std::uint8_t kNtpModeClient = 3;
inline constexpr std::uint8_t kNtpModeServer = 4;
/// Leap indicator 3: the clock is not synchronized (a client must not use the answer).
inline constexpr std::uint8_t kNtpLeapUnsynchronized = 3;
/// Seconds from the NTP epoch (1900) to the Unix epoch (1970).
inline constexpr std::int64_t kNtpUnixEpochOffsetS = 2'208'988'800;
/// The reference id chrony gives a server serving its local clock ("local" directive):
/// 127.127.1.1.
inline constexpr std::uint32_t kNtpLocalClockReferenceId = 0x7F7F0101;

/// One NTP header, fields as on the wire (timestamps raw 32.32, era-relative).
struct NtpPacket {
  std::uint8_t leap = 0;
  std::uint8_t version = kNtpVersion;
  std::uint8_t mode = kNtpModeClient;
  std::uint8_t stratum = 0;
  std::int8_t poll_log2_s = 0;
  std::int8_t precision_log2_s = 0;
  std::uint32_t root_delay = 0;       ///< 16.16 seconds
  std::uint32_t root_dispersion = 0;  ///< 16.16 seconds
  std::uint32_t reference_id = 0;
  std::uint64_t reference_timestamp = 0;
  std::uint64_t origin_timestamp = 0;
  std::uint64_t receive_timestamp = 0;
  std::uint64_t transmit_timestamp = 0;
  friend bool operator==(const NtpPacket&, const NtpPacket&) = default;
};

/// The 48 bytes of `packet` (fields masked to their widths: leap 2 bits, version and mode 3).
std::array<std::uint8_t, kNtpPacketBytes> EncodeNtp(const NtpPacket& packet);

/// Whether `bytes` is an NTP packet of a version this reads (3 or 4): 48 bytes plus a multiple
/// of 4, a mode of 1-5. (The rig's own datagrams start "TGRT", version bits 2, and are 54 + 36 n
/// bytes: never NTP, not even with a bit flipped.)
bool LooksLikeNtp(std::span<const std::uint8_t> bytes);
/// The header of an NTP packet, or nothing when LooksLikeNtp is false.
std::optional<NtpPacket> DecodeNtp(std::span<const std::uint8_t> bytes);

/// A Unix time in nanoseconds as a 32.32 NTP timestamp (its era dropped), rounded to the
/// nearest 2^-32 s: the round trip through UnixNsFromNtp is exact.
std::uint64_t NtpFromUnixNs(core::TimeNs unix_ns);
/// The Unix time of NTP timestamp `ntp`, in the era that puts it nearest to `near_unix_ns`
/// (within 68 years: RFC 5905's era rule, so 2036's wrap is crossed).
core::TimeNs UnixNsFromNtp(std::uint64_t ntp, core::TimeNs near_unix_ns);

/// 16.16 fixed-point seconds (root delay, root dispersion) from and to seconds (clamped to
/// 0-65535 s).
double NtpShortSeconds(std::uint32_t value);
std::uint32_t NtpShortFromSeconds(double seconds);

/// The kiss code of a kiss-o'-death packet (stratum 0: the reference id's four ASCII
/// letters, e.g. "RATE", "DENY", "RSTR"); empty when stratum is not 0.
std::string NtpKissCode(const NtpPacket& packet);

/// What a server says of itself in its answers.
struct NtpServerIdentity {
  /// A server of its own local clock: stratum 10 and reference id 127.127.1.1, as chrony's
  /// `local` directive (stratum 10 by default) answers.
  std::uint8_t stratum = 10;
  std::uint32_t reference_id = kNtpLocalClockReferenceId;
  /// About a microsecond: what software timestamps resolve.
  std::int8_t precision_log2_s = -20;
};

/// A client's request sent at `t1_ns` (its clock, as Unix ns): mode 3, version 4, leap 3 (the
/// client is not synchronized itself, as ntpdate and chrony's client send), its poll interval.
NtpPacket NtpClientRequest(core::TimeNs t1_ns, std::int8_t poll_log2_s);

/// The server's answer (mode 4) to `request`, which arrived at `receive_ns` and leaves at
/// `transmit_ns` (server clock): the request's version and poll, the request's transmit
/// timestamp echoed as origin, the identity's stratum, precision and reference id, the
/// reference time the receive time (a local clock is its own reference), no root delay, a
/// root dispersion of the precision. Nothing for a packet that is not a client's (mode 3).
std::optional<NtpPacket> NtpServerReply(const NtpPacket& request, core::TimeNs receive_ns,
                                        core::TimeNs transmit_ns,
                                        const NtpServerIdentity& identity = {});

/// What a client makes of an answer, before matching its origin to a request it sent.
enum class NtpReplyVerdict {
  kUsable,          ///< a server's answer with time
  kNotAServer,      ///< a mode other than 4
  kKissOfDeath,     ///< stratum 0: a kiss code (RATE, DENY, RSTR, ...)
  kUnsynchronized,  ///< leap 3 or stratum 16 or more: the server has no time to give
};
NtpReplyVerdict CheckNtpReply(const NtpPacket& reply);

/// "127.127.1.1" for stratum 2-15 and 0x7F7F0101, a quoted ASCII name for 0-1 ("LOCL").
std::string NtpReferenceIdText(const NtpPacket& packet);

}  // namespace trigait::rig
