#include "rig/wire_format.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string_view>

#include "core/random.h"

namespace trigait::rig {
namespace {

MeasurementMessage SampleMeasurement() {
  MeasurementMessage m;
  m.sensor_index = 2;
  m.cycle = 123456789;
  m.frame_sequence = 0xFEDCBA9876543210ULL;
  m.device_timestamp_ticks = 0xDEADBEEF;
  m.capture_time_ns = -42;
  m.send_time_ns = 1'700'000'000'123'456'789LL;
  for (int i = 0; i < 6; ++i) {
    WireJoint j;
    j.joint = static_cast<core::JointId>(i);
    j.state = static_cast<core::TrackingState>(i % 3);
    j.patch_valid_px = static_cast<std::uint16_t>(400 - i);
    j.depth_m = 3.0 + 0.1 * i;
    j.theta1_rad = -0.3 + 0.05 * i;
    j.theta2_rad = 0.2 - 0.07 * i;
    j.tracker_depth_m = 3.1 + 0.1 * i;
    m.joints.push_back(j);
  }
  return m;
}

// The rig's own (checksummed) datagrams; the clock sync's NTP packets are tested in
// ntp_test.cc.
std::vector<Message> SampleMessages() { return {SampleMeasurement(), MeasurementMessage{}}; }

TEST(WireFormatTest, Crc32MatchesTheStandardCheckValue) {
  const std::string_view check = "123456789";
  const std::vector<std::uint8_t> bytes(check.begin(), check.end());
  EXPECT_EQ(Crc32(bytes), 0xCBF43926U);
  EXPECT_EQ(Crc32({}), 0U);
}

TEST(WireFormatTest, RoundTripsEveryMessageType) {
  for (const Message& message : SampleMessages()) {
    const auto bytes = Encode(message);
    const DecodeResult decoded = Decode(bytes);
    ASSERT_TRUE(decoded.ok()) << DecodeErrorName(decoded.error());
    EXPECT_EQ(decoded.message(), message);
  }
}

// NTP packets go through Encode and Decode as they are (48 bytes, rig/ntp.h).
TEST(WireFormatTest, ClockSyncIsNtp) {
  NtpPacket request = NtpClientRequest(1'700'000'000'123'456'789, 0);
  const auto bytes = Encode(Message{request});
  ASSERT_EQ(bytes.size(), kNtpPacketBytes);
  EXPECT_EQ(bytes[0], 0xE3);  // leap 3, version 4, mode 3
  const DecodeResult decoded = Decode(bytes);
  ASSERT_TRUE(decoded.ok());
  EXPECT_EQ(std::get<NtpPacket>(decoded.message()), request);
  // The rig's datagrams are never taken for NTP: their first byte has version bits 2.
  EXPECT_FALSE(LooksLikeNtp(Encode(SampleMeasurement())));
}

TEST(WireFormatTest, LayoutIsExplicitLittleEndian) {
  MeasurementMessage empty;
  empty.sensor_index = 0x0102;
  const auto bytes = Encode(empty);
  ASSERT_EQ(bytes.size(), kWireHeaderBytes + 40 + kWireTrailerBytes);
  // "TGRT", version, type 3, body length 40, then the sensor index least significant byte
  // first.
  const std::vector<std::uint8_t> head = {'T', 'G', 'R', 'T', kWireVersion, 3, 40, 0, 0, 0, 2, 1};
  EXPECT_TRUE(std::equal(head.begin(), head.end(), bytes.begin()));
  // The trailer is the CRC-32 of everything before it, little-endian.
  const std::uint32_t crc = Crc32(std::span(bytes).first(bytes.size() - 4));
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(bytes[bytes.size() - 4 + i], (crc >> (8 * i)) & 0xFF) << "trailer byte " << i;
  }
  // A measurement is 40 + 36 n bytes of body.
  EXPECT_EQ(Encode(SampleMeasurement()).size(), kWireHeaderBytes + 40 + 36 * 6 + kWireTrailerBytes);
}

TEST(WireFormatTest, EveryTruncationIsRejected) {
  for (const Message& message : SampleMessages()) {
    const auto bytes = Encode(message);
    for (std::size_t size = 0; size < bytes.size(); ++size) {
      const DecodeResult decoded = Decode(std::span(bytes).first(size));
      ASSERT_FALSE(decoded.ok()) << "prefix " << size;
      EXPECT_EQ(decoded.error(), DecodeError::kTruncated) << "prefix " << size;
    }
    // A byte too many is a length error.
    auto longer = bytes;
    longer.push_back(0);
    EXPECT_EQ(Decode(longer).error(), DecodeError::kBadLength);
  }
}

TEST(WireFormatTest, EverySingleBitFlipIsRejected) {
  for (const Message& message : SampleMessages()) {
    const auto bytes = Encode(message);
    for (std::size_t i = 0; i < bytes.size(); ++i) {
      for (int bit = 0; bit < 8; ++bit) {
        auto flipped = bytes;
        flipped[i] = static_cast<std::uint8_t>(flipped[i] ^ (1U << bit));
        EXPECT_FALSE(Decode(flipped).ok()) << "byte " << i << " bit " << bit;
      }
    }
  }
}

TEST(WireFormatTest, HeaderErrorsAreTyped) {
  auto bytes = Encode(MeasurementMessage{});
  auto bad = bytes;
  bad[0] = 'X';
  EXPECT_EQ(Decode(bad).error(), DecodeError::kBadMagic);
  bad = bytes;
  bad[4] = kWireVersion + 1;
  EXPECT_EQ(Decode(bad).error(), DecodeError::kBadVersion);
  bad[4] = 1;  // version 1 (no tracker depth) is refused too
  EXPECT_EQ(Decode(bad).error(), DecodeError::kBadVersion);
  bad[4] = 2;  // and version 2 (sync in its own messages)
  EXPECT_EQ(Decode(bad).error(), DecodeError::kBadVersion);
  bad = bytes;
  bad[5] = 9;
  EXPECT_EQ(Decode(bad).error(), DecodeError::kUnknownType);
  bad[5] = 1;  // version 2's sync request is no type of version 3
  EXPECT_EQ(Decode(bad).error(), DecodeError::kUnknownType);
  bad = bytes;
  bad[9] = 0x7F;  // body length over the limit
  EXPECT_EQ(Decode(bad).error(), DecodeError::kBadLength);
  bad = bytes;
  bad[12] ^= 0x10;
  EXPECT_EQ(Decode(bad).error(), DecodeError::kBadChecksum);
  EXPECT_EQ(Decode(std::span(bytes).first(2)).error(), DecodeError::kTruncated);
}

// Re-frames a body with a valid header and checksum, to reach the body checks.
std::vector<std::uint8_t> Reframe(std::vector<std::uint8_t> bytes) {
  // (erase, not resize: GCC 12 misreads resize(size - 4) under the sanitizers as a huge memset.)
  if (bytes.size() < 4) return bytes;
  bytes.erase(bytes.end() - 4, bytes.end());
  const std::uint32_t crc = Crc32(bytes);
  for (int i = 0; i < 4; ++i) bytes.push_back(static_cast<std::uint8_t>(crc >> (8 * i)));
  return bytes;
}

TEST(WireFormatTest, BadFieldValuesAreRejectedEvenWithAValidChecksum) {
  const auto bytes = Encode(SampleMeasurement());
  const std::size_t joint0 = kWireHeaderBytes + 40;
  auto bad = bytes;
  bad[joint0] = 7;  // joint id out of range
  EXPECT_EQ(Decode(Reframe(bad)).error(), DecodeError::kBadFieldValue);
  bad = bytes;
  bad[joint0 + 1] = 3;  // tracking state out of range
  EXPECT_EQ(Decode(Reframe(bad)).error(), DecodeError::kBadFieldValue);
  bad = bytes;
  bad[joint0 + 36] = bad[joint0];  // the same joint twice
  EXPECT_EQ(Decode(Reframe(bad)).error(), DecodeError::kBadFieldValue);
  bad = bytes;
  bad[joint0 + 4 + 7] = 0xFF;  // depth: sign and exponent all ones -> NaN
  bad[joint0 + 4 + 6] = 0xF8;
  EXPECT_EQ(Decode(Reframe(bad)).error(), DecodeError::kBadFieldValue);
  // A joint count that disagrees with the body length.
  bad = bytes;
  bad[joint0 - 2] = 5;
  EXPECT_EQ(Decode(Reframe(bad)).error(), DecodeError::kBadLength);
  // Angles of 90 degrees or more.
  MeasurementMessage m = SampleMeasurement();
  m.joints[0].theta1_rad = 1.6;
  EXPECT_EQ(Decode(Encode(m)).error(), DecodeError::kBadFieldValue);
  // A negative or non-finite tracker depth.
  m = SampleMeasurement();
  m.joints[2].tracker_depth_m = -0.1;
  EXPECT_EQ(Decode(Encode(m)).error(), DecodeError::kBadFieldValue);
  m.joints[2].tracker_depth_m = std::numeric_limits<double>::infinity();
  EXPECT_EQ(Decode(Encode(m)).error(), DecodeError::kBadFieldValue);
}

TEST(WireFormatTest, RandomBytesAndRandomMutationsNeverCrash) {
  // 20000 random strings and 20000 mutated valid messages: every decode returns; a mutation
  // that still decodes must re-encode to the same bytes (the format has one encoding).
  core::Rng rng(20240611);
  const auto valid = Encode(SampleMeasurement());
  int decoded_ok = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    std::vector<std::uint8_t> bytes(rng.NextU64() % 300);
    for (auto& b : bytes) b = static_cast<std::uint8_t>(rng.NextU64());
    if (trial % 2 == 0 && bytes.size() >= 4) {  // often get past the magic
      bytes[0] = 'T';
      bytes[1] = 'G';
      bytes[2] = 'R';
      bytes[3] = 'T';
    }
    // (Random bytes that look like NTP decode as an NTP header: ntp_test.cc.)
    EXPECT_EQ(Decode(bytes).ok(), LooksLikeNtp(bytes));
  }
  for (int trial = 0; trial < 20000; ++trial) {
    auto bytes = valid;
    const int edits = 1 + static_cast<int>(rng.NextU64() % 4);
    for (int e = 0; e < edits; ++e) {
      bytes[rng.NextU64() % bytes.size()] = static_cast<std::uint8_t>(rng.NextU64());
    }
    if (trial % 2 == 0) bytes = Reframe(bytes);  // valid checksum: exercises the body checks
    const DecodeResult result = Decode(bytes);
    if (result.ok() && std::holds_alternative<NtpPacket>(result.message())) {
      // A first byte edited into NTP's: the header of the first 48 bytes.
      const auto header = Encode(result.message());
      EXPECT_TRUE(std::equal(header.begin(), header.end(), bytes.begin()));
    } else if (result.ok()) {
      ++decoded_ok;
      EXPECT_EQ(Encode(result.message()), bytes);
    }
  }
  // Many reframed mutations are valid messages (an edit of a float or of an unchecked field),
  // so the re-encoding check ran on each of them. Measured: 6737; bound 6000.
  EXPECT_GT(decoded_ok, 6000);
}

TEST(WireFormatTest, EncodeRefusesTooManyJoints) {
  MeasurementMessage m;
  m.joints.resize(kWireMaxJoints + 1);
  EXPECT_THROW(Encode(m), std::invalid_argument);
}

}  // namespace
}  // namespace trigait::rig
