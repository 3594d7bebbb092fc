// Authenticated datagrams (rig/datagram_auth.h): seal/open, the per-sender binding, tampering,
// the replay window, the key file's rules.
#include "rig/datagram_auth.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace trigait::rig {
namespace {

RigKey KeyOfByte(std::uint8_t value) {
  RigKey key;
  key.bytes.fill(value);
  return key;
}

std::vector<std::uint8_t> Payload() { return {1, 2, 3, 4, 5, 6, 7, 8, 9, 10}; }

TEST(DatagramAuthTest, SealedDatagramsOpenAsTheirSender) {
  const DatagramAuth auth(KeyOfByte(7));
  const std::vector<std::uint8_t> sealed = auth.Seal(Payload(), 2, 123456789);
  EXPECT_EQ(sealed.size(), Payload().size() + kAuthTrailerBytes);
  const DatagramAuth::Opened opened = auth.Open(sealed);
  ASSERT_TRUE(opened.authentic);
  EXPECT_TRUE(opened.has_trailer);
  EXPECT_EQ(opened.sender, 2u);
  EXPECT_EQ(opened.sequence, 123456789u);
  EXPECT_EQ(std::vector<std::uint8_t>(opened.payload.begin(), opened.payload.end()), Payload());
}

TEST(DatagramAuthTest, AWrongKeyATamperedByteOrAnotherSendersIdFails) {
  const DatagramAuth auth(KeyOfByte(7));
  const DatagramAuth other(KeyOfByte(8));
  const std::vector<std::uint8_t> sealed = auth.Seal(Payload(), 2, 5);
  EXPECT_FALSE(other.Open(sealed).authentic);
  // Every single bit flipped anywhere (payload, trailer, tag) fails.
  for (std::size_t byte = 0; byte < sealed.size(); ++byte) {
    for (int bit = 0; bit < 8; ++bit) {
      std::vector<std::uint8_t> tampered = sealed;
      tampered[byte] ^= static_cast<std::uint8_t>(1 << bit);
      EXPECT_FALSE(auth.Open(tampered).authentic) << byte << " " << bit;
    }
  }
  // Claiming to be sensor 1 with sensor 2's tag: the keys differ.
  std::vector<std::uint8_t> relabelled = sealed;
  relabelled[Payload().size() + 4] = 1;
  EXPECT_FALSE(auth.Open(relabelled).authentic);
  // Short or plain datagrams never authenticate, and are never read beyond their end.
  EXPECT_FALSE(auth.Open(Payload()).authentic);
  EXPECT_FALSE(auth.Open(Payload()).has_trailer);
  EXPECT_TRUE(other.Open(sealed).has_trailer);
  EXPECT_FALSE(auth.Open({}).authentic);
  EXPECT_FALSE(auth.Open(std::span(sealed).first(kAuthTrailerBytes - 1)).authentic);
}

TEST(ReplayWindowTest, RejectsRepeatsAndTheTooOldAcceptsOutOfOrder) {
  ReplayWindow window;
  EXPECT_TRUE(window.Accept(1000));
  EXPECT_FALSE(window.Accept(1000));
  EXPECT_TRUE(window.Accept(1002));
  EXPECT_TRUE(window.Accept(1001));  // late, within the window
  EXPECT_FALSE(window.Accept(1001));
  EXPECT_TRUE(window.Accept(5000));
  EXPECT_FALSE(window.Accept(5000 - ReplayWindow::kWindow));  // older than the window
  EXPECT_TRUE(window.Accept(5000 - ReplayWindow::kWindow + 1));
  EXPECT_FALSE(window.Accept(1002));
  // A long run in order and every one replayed.
  ReplayWindow run;
  for (std::uint64_t s = 1; s <= 10000; ++s) ASSERT_TRUE(run.Accept(s)) << s;
  for (std::uint64_t s = 10000 - ReplayWindow::kWindow + 1; s <= 10000; ++s) {
    ASSERT_FALSE(run.Accept(s)) << s;
  }
  // A jump far ahead clears the window.
  EXPECT_TRUE(run.Accept(1'000'000));
  EXPECT_TRUE(run.Accept(1'000'000 - 5));
  EXPECT_EQ(run.highest(), 1'000'000u);
}

TEST(KeyFileTest, AKeyFileIsTheOwnersAloneAndWellFormed) {
  const std::string folder = testing::TempDir() + "/trigait_key_test";
  std::filesystem::remove_all(folder);
  std::filesystem::create_directories(folder);
  const std::string path = folder + "/rig.key";
  WriteNewKeyFile(path);
  EXPECT_EQ(std::filesystem::status(path).permissions() & std::filesystem::perms::all,
            std::filesystem::perms::owner_read | std::filesystem::perms::owner_write);
  const RigKey key = ReadKeyFile(path);
  EXPECT_THROW(WriteNewKeyFile(path), std::runtime_error);  // never overwritten
  // Two keys differ (random).
  WriteNewKeyFile(folder + "/other.key");
  EXPECT_NE(ReadKeyFile(folder + "/other.key").bytes, key.bytes);
  // Readable by others: refused, saying how to mend it.
  ::chmod(path.c_str(), 0644);
  try {
    ReadKeyFile(path);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("chmod 600"), std::string::npos) << e.what();
  }
  // Missing, or malformed.
  EXPECT_THROW(ReadKeyFile(folder + "/none.key"), std::runtime_error);
  const std::string bad = folder + "/bad.key";
  std::ofstream(bad) << "trigait-key-v1 12345\n";
  ::chmod(bad.c_str(), 0600);
  try {
    ReadKeyFile(bad);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("64 hex digits"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace trigait::rig
