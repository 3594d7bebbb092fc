#pragma once
// The rig's datagrams, byte for byte. Clock sync is NTPv4 (rig/ntp.h: a 48-byte NTP packet, mode
// 3 from a client, mode 4 from the server), recognized by its first byte (version 3 or 4; the
// rig's own datagrams start with "T", version bits 2). Every other message is
//   offset 0  magic        u32  0x54524754 ("TGRT" on the wire)
//          4  version      u8   kWireVersion
//          5  type         u8   MessageType
//          6  body_length  u32  bytes of body that follow
//         10  body         body_length bytes (layout per type below)
//   10+len    crc32        u32  CRC-32 (IEEE 802.3, reflected, poly 0xEDB88320) of bytes [0,
//   10+len)
// All integers little-endian, written byte by byte (never a struct memcpy); float64 as the
// little-endian bytes of its IEEE-754 bit pattern; signed integers two's complement.
// Bodies:
//   Measurement  (40 + 36 n): sensor_index u16, cycle i64, frame_sequence u64,
//                device_timestamp_ticks u32, capture_time_ns i64, send_time_ns i64,
//                joint_count u16, then per joint: joint u8, state u8, patch_valid_px u16,
//                depth_m f64, theta1_rad f64, theta2_rad f64, tracker_depth_m f64.
// Version 2 added tracker_depth_m; version 3 moved the clock sync to NTPv4 (types 1 and 2, the
// old sync request and response, are gone). Older versions are refused as bad_version.
// Decoding checks, in order: truncated header, magic, version, type, body_length against the
// limit and against the datagram size, checksum, the body's exact length, field values
// (joint ids and states in range, no joint twice, finite depths >= 0 and |theta| < pi/2).
#include <cstdint>
#include <span>
#include <string_view>
#include <variant>
#include <vector>

#include "core/time.h"
#include "rig/measurement.h"
#include "rig/ntp.h"

namespace trigait::rig {

inline constexpr std::uint32_t kWireMagic = 0x54524754;
inline constexpr std::uint8_t kWireVersion = 3;
inline constexpr std::size_t kWireHeaderBytes = 10;
inline constexpr std::size_t kWireTrailerBytes = 4;
/// The largest body a decoder accepts (bounded by the transport's payload limit).
inline constexpr std::size_t kWireMaxBodyBytes = 60'000;
/// The most joints one Measurement carries.
inline constexpr std::size_t kWireMaxJoints = 64;

enum class MessageType : std::uint8_t { kMeasurement = 3 };

/// One joint on the wire (the JointMeasurement of a client).
struct WireJoint {
  core::JointId joint = core::JointId::kHipLeft;
  core::TrackingState state = core::TrackingState::kNotTracked;
  std::uint16_t patch_valid_px = 0;
  double depth_m = 0.0;
  double theta1_rad = 0.0;
  double theta2_rad = 0.0;
  double tracker_depth_m = 0.0;
  friend bool operator==(const WireJoint&, const WireJoint&) = default;
};

/// One client's measurements of one cycle.
struct MeasurementMessage {
  std::uint16_t sensor_index = 0;
  std::int64_t cycle = 0;
  std::uint64_t frame_sequence = 0;
  std::uint32_t device_timestamp_ticks = 0;
  /// When the frame was captured, synchronized clock, nanoseconds.
  core::TimeNs capture_time_ns = 0;
  /// When the datagram was sent, synchronized clock, nanoseconds.
  core::TimeNs send_time_ns = 0;
  std::vector<WireJoint> joints;
  friend bool operator==(const MeasurementMessage&, const MeasurementMessage&) = default;
};

using Message = std::variant<NtpPacket, MeasurementMessage>;

/// Why a datagram could not be decoded.
enum class DecodeError {
  kTruncated,      ///< Shorter than its header or than its header says.
  kBadMagic,       ///< Not a trigait datagram.
  kBadVersion,     ///< Another protocol version.
  kUnknownType,    ///< A message type this version does not know.
  kBadLength,      ///< body_length over the limit, trailing bytes, or a body of the wrong size.
  kBadChecksum,    ///< CRC-32 mismatch.
  kBadFieldValue,  ///< A field out of range (joint id, state, non-finite or impossible value).
};

/// "truncated", "bad_magic", ...
std::string_view DecodeErrorName(DecodeError error);

/// A decoded message or why there is none.
struct DecodeResult {
  std::variant<Message, DecodeError> value;
  bool ok() const { return std::holds_alternative<Message>(value); }
  const Message& message() const { return std::get<Message>(value); }
  DecodeError error() const { return std::get<DecodeError>(value); }
};

/// Encodes a message. Throws std::invalid_argument for a Measurement with more than
/// kWireMaxJoints joints (which the decoder would reject).
std::vector<std::uint8_t> Encode(const Message& message);
/// Decodes any byte string (an NTP packet as its header: rig/ntp.h); never crashes, never reads
/// out of bounds.
DecodeResult Decode(std::span<const std::uint8_t> bytes);

/// CRC-32 (IEEE 802.3) of `bytes`; Crc32("123456789") == 0xCBF43926.
std::uint32_t Crc32(std::span<const std::uint8_t> bytes);

/// Conversions between the client's measurements and the wire.
WireJoint ToWire(const JointMeasurement& m);
JointMeasurement FromWire(const WireJoint& w);

}  // namespace trigait::rig
