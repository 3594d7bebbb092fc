#include "rig/datagram_auth.h"

#include <fcntl.h>
#include <sodium.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <stdexcept>

namespace trigait::rig {
namespace {

constexpr char kKeyFileHeader[] = "trigait-key-v1 ";
constexpr char kKdfContext[crypto_kdf_CONTEXTBYTES + 1] = "trigaitK";

void InitSodium() {
  if (sodium_init() < 0) throw std::runtime_error("libsodium could not be initialized");
}

void PutUnsigned(std::vector<std::uint8_t>& out, std::uint64_t value, int bytes) {
  for (int i = 0; i < bytes; ++i) out.push_back(static_cast<std::uint8_t>(value >> (8 * i)));
}

std::uint64_t GetUnsigned(std::span<const std::uint8_t> in, std::size_t at, int bytes) {
  std::uint64_t value = 0;
  for (int i = 0; i < bytes; ++i) {
    value |= static_cast<std::uint64_t>(in[at + static_cast<std::size_t>(i)]) << (8 * i);
  }
  return value;
}

}  // namespace

RigKey ReadKeyFile(const std::string& path) {
  // Only its owner may read it: a key others can read authenticates them too.
  struct stat status {};
  if (::stat(path.c_str(), &status) != 0) {
    throw std::runtime_error("key file " + path + ": " + std::strerror(errno));
  }
  if ((status.st_mode & (S_IRWXG | S_IRWXO)) != 0) {
    throw std::runtime_error("key file " + path +
                             ": readable or writable by group or others; make it the owner's "
                             "alone (chmod 600 " +
                             path + ")");
  }
  std::ifstream file(path);
  std::string line;
  if (!file || !std::getline(file, line)) {
    throw std::runtime_error("key file " + path + ": cannot be read");
  }
  // "trigait-key-v1 " and 64 hex digits.
  const std::string header = kKeyFileHeader;
  if (line.rfind(header, 0) != 0) {
    throw std::runtime_error("key file " + path + ": the first line must start with '" + header +
                             "' (make one with trigait keygen)");
  }
  const std::string hex = line.substr(header.size());
  RigKey key;
  std::size_t decoded = 0;
  if (hex.size() != 64 ||
      sodium_hex2bin(key.bytes.data(), key.bytes.size(), hex.data(), hex.size(), nullptr, &decoded,
                     nullptr) != 0 ||
      decoded != key.bytes.size()) {
    throw std::runtime_error("key file " + path + ": the key must be 64 hex digits, got '" +
                             hex.substr(0, 80) + "'");
  }
  return key;
}

void WriteNewKeyFile(const std::string& path) {
  InitSodium();
  RigKey key;
  crypto_kdf_keygen(key.bytes.data());
  std::array<char, 65> hex{};
  sodium_bin2hex(hex.data(), hex.size(), key.bytes.data(), key.bytes.size());
  // Created with mode 0600, never over an existing file.
  FILE* file = nullptr;
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0600);
  if (fd >= 0) file = ::fdopen(fd, "w");
  if (file == nullptr) {
    const std::string reason = std::strerror(errno);
    if (fd >= 0) ::close(fd);
    throw std::runtime_error("key file " + path + ": cannot be created: " + reason);
  }
  const bool written = std::fprintf(file, "%s%s\n", kKeyFileHeader, hex.data()) > 0;
  const bool closed = std::fclose(file) == 0;
  sodium_memzero(key.bytes.data(), key.bytes.size());
  if (!written || !closed) throw std::runtime_error("key file " + path + ": write failed");
}

DatagramAuth::DatagramAuth(const RigKey& master) : master_(master) { InitSodium(); }

const std::array<std::uint8_t, 32>& DatagramAuth::KeyOf(std::uint16_t sender) const {
  auto found = derived_.find(sender);
  if (found == derived_.end()) {
    std::array<std::uint8_t, 32> key{};
    crypto_kdf_derive_from_key(key.data(), key.size(), std::uint64_t{sender} + 1, kKdfContext,
                               master_.bytes.data());
    found = derived_.emplace(sender, key).first;
  }
  return found->second;
}

std::vector<std::uint8_t> DatagramAuth::Seal(std::span<const std::uint8_t> payload,
                                             std::uint16_t sender, std::uint64_t sequence) const {
  std::vector<std::uint8_t> out;
  out.reserve(payload.size() + kAuthTrailerBytes);
  out.assign(payload.begin(), payload.end());
  PutUnsigned(out, kAuthMagic, 4);
  PutUnsigned(out, sender, 2);
  PutUnsigned(out, sequence, 8);
  // The tag covers everything before it.
  std::array<std::uint8_t, crypto_auth_BYTES> tag{};
  crypto_auth(tag.data(), out.data(), out.size(), KeyOf(sender).data());
  out.insert(out.end(), tag.begin(), tag.end());
  return out;
}

DatagramAuth::Opened DatagramAuth::Open(std::span<const std::uint8_t> datagram) const {
  Opened opened;
  if (datagram.size() < kAuthTrailerBytes) return opened;
  const std::size_t trailer = datagram.size() - kAuthTrailerBytes;
  if (GetUnsigned(datagram, trailer, 4) != kAuthMagic) return opened;
  opened.has_trailer = true;
  opened.sender = static_cast<std::uint16_t>(GetUnsigned(datagram, trailer + 4, 2));
  opened.sequence = GetUnsigned(datagram, trailer + 6, 8);
  const std::size_t tagged = datagram.size() - kAuthTagBytes;
  opened.authentic = crypto_auth_verify(datagram.data() + tagged, datagram.data(), tagged,
                                        KeyOf(opened.sender).data()) == 0;
  if (opened.authentic) opened.payload = datagram.first(trailer);
  return opened;
}

bool ReplayWindow::Accept(std::uint64_t sequence) {
  // Ahead of the highest: slide the window (clearing the bits it passes), then mark.
  if (!any_ || sequence > highest_) {
    const std::uint64_t advance = any_ ? sequence - highest_ : kWindow;
    if (advance >= kWindow) {
      bits_.fill(0);
    } else {
      for (std::uint64_t s = highest_ + 1; s <= sequence; ++s)
        bits_[(s / 64) % bits_.size()] &= ~(1ULL << (s % 64));
    }
    any_ = true;
    highest_ = sequence;
    bits_[(sequence / 64) % bits_.size()] |= 1ULL << (sequence % 64);
    return true;
  }
  // Too old, or seen.
  if (highest_ - sequence >= kWindow) return false;
  std::uint64_t& word = bits_[(sequence / 64) % bits_.size()];
  const std::uint64_t bit = 1ULL << (sequence % 64);
  if ((word & bit) != 0) return false;
  word |= bit;
  return true;
}

}  // namespace trigait::rig
