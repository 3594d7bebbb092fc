#include "rig/ntp.h"

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <vector>

#include "core/random.h"

namespace trigait::rig {
namespace {

// RFC 5905's layout, byte for byte: big-endian, LI/VN/mode in the first byte.
TEST(NtpTest, EncodesTheRfcLayout) {
  NtpPacket p;
  p.leap = 1;
  p.version = 4;
  p.mode = kNtpModeServer;
  p.stratum = 2;
  p.poll_log2_s = 6;
  p.precision_log2_s = -20;
  p.root_delay = 0x00010203;
  p.root_dispersion = 0x04050607;
  p.reference_id = 0xC0A80001;  // 192.168.0.1
  p.reference_timestamp = 0x1112131415161718ULL;
  p.origin_timestamp = 0x2122232425262728ULL;
  p.receive_timestamp = 0x3132333435363738ULL;
  p.transmit_timestamp = 0x4142434445464748ULL;
  const auto bytes = EncodeNtp(p);
  EXPECT_EQ(bytes[0], (1 << 6) | (4 << 3) | 4);
  EXPECT_EQ(bytes[1], 2);
  EXPECT_EQ(bytes[2], 6);
  EXPECT_EQ(bytes[3], 0xEC);  // -20
  const std::array<std::uint8_t, 8> delay_dispersion = {0, 1, 2, 3, 4, 5, 6, 7};
  EXPECT_TRUE(std::equal(delay_dispersion.begin(), delay_dispersion.end(), bytes.begin() + 4));
  EXPECT_EQ(bytes[12], 0xC0);
  EXPECT_EQ(bytes[16], 0x11);
  EXPECT_EQ(bytes[23], 0x18);
  EXPECT_EQ(bytes[24], 0x21);
  EXPECT_EQ(bytes[32], 0x31);
  EXPECT_EQ(bytes[40], 0x41);
  EXPECT_EQ(bytes[47], 0x48);
  const auto decoded = DecodeNtp(bytes);
  ASSERT_TRUE(decoded.has_value());
  EXPECT_EQ(*decoded, p);
  EXPECT_EQ(NtpReferenceIdText(p), "192.168.0.1");
}

// Timestamps: 1900-based seconds, the Unix epoch 2,208,988,800 s later; nanoseconds survive the
// round trip exactly (2^-32 s is finer than 1 ns), before 1970 too.
TEST(NtpTest, TimestampsRoundTripToTheNanosecond) {
  EXPECT_EQ(NtpFromUnixNs(0), static_cast<std::uint64_t>(kNtpUnixEpochOffsetS) << 32);
  EXPECT_EQ(NtpFromUnixNs(500'000'000) & 0xFFFFFFFFULL, 1ULL << 31);  // half a second
  core::Rng rng(5905);
  for (int i = 0; i < 100000; ++i) {
    // Anything from 1900 to 2100.
    const auto unix_ns = static_cast<core::TimeNs>(rng.NextU64() % 6'311'390'400'000'000'000ULL) -
                         kNtpUnixEpochOffsetS * 1'000'000'000LL;
    ASSERT_EQ(UnixNsFromNtp(NtpFromUnixNs(unix_ns), unix_ns), unix_ns) << unix_ns;
  }
  // The simulation's clocks start near 0 (1970), some a little before it.
  EXPECT_EQ(UnixNsFromNtp(NtpFromUnixNs(-120'250'000), 0), -120'250'000);
}

// Era 1 begins 2036-02-07 06:28:16 UTC: a timestamp just past the wrap is read in era 1 from a
// pivot just before it, and one just before it from a pivot just after.
TEST(NtpTest, TheEraIsTheOneNearestThePivot) {
  const core::TimeNs wrap_unix_ns = ((1LL << 32) - kNtpUnixEpochOffsetS) * 1'000'000'000LL;
  const core::TimeNs after = wrap_unix_ns + 3'000'000'000LL;
  const core::TimeNs before = wrap_unix_ns - 3'000'000'000LL;
  EXPECT_LT(NtpFromUnixNs(after) >> 32, 10u);  // seconds wrapped to ~3
  EXPECT_EQ(UnixNsFromNtp(NtpFromUnixNs(after), before), after);
  EXPECT_EQ(UnixNsFromNtp(NtpFromUnixNs(before), after), before);
  // 2026 against a pivot in 2026.
  const core::TimeNs now = 1'798'000'000'000'000'000LL;
  EXPECT_EQ(UnixNsFromNtp(NtpFromUnixNs(now + 17), now), now + 17);
}

// Short (16.16) values, kiss codes and the reference id's text.
TEST(NtpTest, ShortValuesAndKissCodes) {
  EXPECT_EQ(NtpShortFromSeconds(1.5), 0x00018000U);
  EXPECT_DOUBLE_EQ(NtpShortSeconds(0x00018000U), 1.5);
  EXPECT_EQ(NtpShortFromSeconds(-1.0), 0U);
  EXPECT_EQ(NtpShortFromSeconds(1e9), 0xFFFFFFFFU);
  NtpPacket kiss;
  kiss.mode = kNtpModeServer;
  kiss.stratum = 0;
  kiss.reference_id = 0x52415445;  // "RATE"
  EXPECT_EQ(NtpKissCode(kiss), "RATE");
  EXPECT_EQ(CheckNtpReply(kiss), NtpReplyVerdict::kKissOfDeath);
  EXPECT_EQ(NtpReferenceIdText(kiss), "\"RATE\"");
  kiss.stratum = 1;
  EXPECT_EQ(NtpKissCode(kiss), "");
  NtpPacket local;
  local.stratum = 10;
  local.reference_id = kNtpLocalClockReferenceId;
  EXPECT_EQ(NtpReferenceIdText(local), "127.127.1.1");
}

// What a client does with answers: only mode 4 with time.
TEST(NtpTest, AClientUsesOnlyAServersAnswerWithTime) {
  const NtpPacket request = NtpClientRequest(1'000'000'123, 4);
  EXPECT_EQ(request.mode, kNtpModeClient);
  EXPECT_EQ(request.leap, kNtpLeapUnsynchronized);
  EXPECT_EQ(CheckNtpReply(request), NtpReplyVerdict::kNotAServer);
  const NtpPacket reply = *NtpServerReply(request, 2'000'000'000, 2'000'010'000);
  EXPECT_EQ(CheckNtpReply(reply), NtpReplyVerdict::kUsable);
  EXPECT_EQ(reply.origin_timestamp, request.transmit_timestamp);
  EXPECT_EQ(UnixNsFromNtp(reply.transmit_timestamp, 0), 2'000'010'000);
  NtpPacket bad = reply;
  bad.leap = kNtpLeapUnsynchronized;
  EXPECT_EQ(CheckNtpReply(bad), NtpReplyVerdict::kUnsynchronized);
  bad = reply;
  bad.stratum = 16;
  EXPECT_EQ(CheckNtpReply(bad), NtpReplyVerdict::kUnsynchronized);
  // A server answers clients only.
  EXPECT_FALSE(NtpServerReply(reply, 1, 2).has_value());
}

// Malformed packets: short ones, versions other than 3 and 4, mode 0, 6 or 7 are not NTP; a
// longer one (extension fields, a MAC) is read by its header. Random bytes never crash.
TEST(NtpTest, MalformedPacketsAreNotNtp) {
  auto bytes = EncodeNtp(NtpClientRequest(5, 0));
  std::vector<std::uint8_t> v(bytes.begin(), bytes.end());
  for (std::size_t size = 0; size < kNtpPacketBytes; ++size) {
    EXPECT_FALSE(DecodeNtp(std::span(v).first(size)).has_value()) << size;
  }
  for (const int version : {0, 1, 2, 5, 6, 7}) {
    auto bad = v;
    bad[0] = static_cast<std::uint8_t>((bad[0] & ~0x38) | (version << 3));
    EXPECT_FALSE(LooksLikeNtp(bad)) << version;
  }
  for (const int mode : {0, 6, 7}) {
    auto bad = v;
    bad[0] = static_cast<std::uint8_t>((bad[0] & ~0x07) | mode);
    EXPECT_FALSE(LooksLikeNtp(bad)) << mode;
  }
  auto odd = v;
  odd.push_back(0);  // not 48 + 4 k bytes
  EXPECT_FALSE(LooksLikeNtp(odd));
  auto longer = v;
  longer.resize(48 + 20, 0xAB);  // a key id and MAC
  ASSERT_TRUE(DecodeNtp(longer).has_value());
  EXPECT_EQ(*DecodeNtp(longer), *DecodeNtp(v));
  core::Rng rng(123);
  int decoded = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    std::vector<std::uint8_t> random(rng.NextU64() % 100);
    for (auto& b : random) b = static_cast<std::uint8_t>(rng.NextU64());
    const auto packet = DecodeNtp(random);
    EXPECT_EQ(packet.has_value(), LooksLikeNtp(random));
    if (packet) {
      ++decoded;
      const auto again = EncodeNtp(*packet);
      EXPECT_TRUE(std::equal(again.begin(), again.end(), random.begin()));
    }
  }
  // 13 of the 100 lengths are 48 + 4 k, and 2/8 x 5/8 of those strings look like NTP: ~400 of
  // 20000 (bound 250).
  EXPECT_GT(decoded, 250);
}

}  // namespace
}  // namespace trigait::rig
