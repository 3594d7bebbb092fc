#pragma once
// Authenticated datagrams. With a rig key, every datagram between the rig's clients and its
// server (measurements, NTP requests and answers) carries a trailer after its bytes:
//   offset n      magic      u32  kAuthMagic ("TGA1")
//          n + 4  sender_id  u16  the sensor's index; kServerSenderId for the server
//          n + 6  sequence   u64  the sender's datagram counter (never repeats: see below)
//          n + 14 tag        32 bytes HMAC-SHA-512-256 (libsodium crypto_auth) of bytes
//                                  [0, n + 14) under the sender's key
// (little-endian, like the wire format). Each sender has its own key, derived from the rig's
// master key with libsodium's crypto_kdf (BLAKE2b; subkey id sender_id + 1, context
// "trigaitK"): a datagram authenticates only as the sensor whose key made it, so a sensor is
// bound to its key, not to the sensor_index it claims. A receiver keeps a ReplayWindow per
// sender: a sequence seen before, or older than the window, is a replay.
// Sequences: a sender starts at its clock's time in microseconds and counts up by one per
// datagram, so a restarted process starts above where the old one stopped (it sends far fewer
// than a million datagrams a second).
#include <array>
#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <vector>

namespace trigait::rig {

inline constexpr std::uint32_t kAuthMagic = 0x31414754;  // "TGA1" on the wire
inline constexpr std::size_t kAuthTagBytes = 32;
inline constexpr std::size_t kAuthTrailerBytes = 4 + 2 + 8 + kAuthTagBytes;
inline constexpr std::uint16_t kServerSenderId = 0xFFFF;

/// The rig's master key (32 bytes).
struct RigKey {
  std::array<std::uint8_t, 32> bytes{};
};

/// Reads a key file: one line "trigait-key-v1 " followed by 64 hex digits (the master key).
/// Throws std::runtime_error naming the file for one that is missing, unreadable, readable or
/// writable by group or others (chmod 600 it), or malformed.
RigKey ReadKeyFile(const std::string& path);
/// Writes a new random master key to `path`, readable by its owner only. Throws
/// std::runtime_error if the file exists or cannot be written.
void WriteNewKeyFile(const std::string& path);

/// Seals and opens datagrams with the keys derived from one master key. Not thread-safe (the
/// derived keys are cached): one per event loop.
class DatagramAuth {
 public:
  explicit DatagramAuth(const RigKey& master);

  /// `payload` with the trailer for `sender` and `sequence`.
  std::vector<std::uint8_t> Seal(std::span<const std::uint8_t> payload, std::uint16_t sender,
                                 std::uint64_t sequence) const;

  /// What Open found.
  struct Opened {
    bool has_trailer = false;  ///< long enough, and the trailer's magic is in place
    bool authentic = false;    ///< the trailer is there and its tag is the sender's
    std::uint16_t sender = 0;
    std::uint64_t sequence = 0;
    std::span<const std::uint8_t> payload;  ///< the bytes before the trailer (if authentic)
  };
  /// Checks a datagram's trailer (constant time in the tag). Never reads out of bounds.
  Opened Open(std::span<const std::uint8_t> datagram) const;

 private:
  const std::array<std::uint8_t, 32>& KeyOf(std::uint16_t sender) const;

  RigKey master_;
  mutable std::map<std::uint16_t, std::array<std::uint8_t, 32>> derived_;
};

/// The sequences of one sender seen lately (the last kWindow): a sliding bitmap, as IPsec's
/// anti-replay window (RFC 4303 3.4.3; RFC 6479).
class ReplayWindow {
 public:
  static constexpr std::uint64_t kWindow = 1024;
  /// True, and remembered, for a sequence not seen and not older than the window below the
  /// highest seen; false for a replay.
  bool Accept(std::uint64_t sequence);
  std::uint64_t highest() const { return highest_; }

 private:
  bool any_ = false;
  std::uint64_t highest_ = 0;
  std::array<std::uint64_t, kWindow / 64> bits_{};
};

}  // namespace trigait::rig
