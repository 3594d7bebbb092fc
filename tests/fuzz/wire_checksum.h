#pragma once
// The fuzz targets' help past the wire format's CRC-32 (rig/wire_format.h): a mutated datagram
// almost never carries the right checksum, so the decoder would refuse nearly every input at
// the checksum and the fuzzer would never reach the body's checks, the server's validation or
// the fusion. These rewrite the trailer a datagram's own header places.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "rig/wire_format.h"

namespace trigait::fuzz {

/// The little-endian u32 at `offset` of `bytes` (the caller checked the length).
inline std::uint32_t LittleEndianU32(std::span<const std::uint8_t> bytes, std::size_t offset) {
  std::uint32_t value = 0;
  for (std::size_t i = 0; i < 4; ++i) value |= std::uint32_t{bytes[offset + i]} << (8 * i);
  return value;
}

/// Sets the CRC-32 trailer of `datagram` to the checksum of the header and body its
/// body_length field (offset 6) covers. False (and `datagram` unchanged) when the header is
/// incomplete or there is no room for the trailer it places; whatever follows the trailer is
/// left as it is (the decoder refuses it as trailing bytes).
inline bool SetWireChecksum(std::vector<std::uint8_t>& datagram) {
  using rig::kWireHeaderBytes;
  using rig::kWireTrailerBytes;
  if (datagram.size() < kWireHeaderBytes + kWireTrailerBytes) return false;
  const std::size_t body_length = LittleEndianU32(datagram, 6);
  if (body_length > datagram.size() - kWireHeaderBytes - kWireTrailerBytes) return false;
  const std::size_t covered = kWireHeaderBytes + body_length;
  const std::uint32_t crc = rig::Crc32(std::span<const std::uint8_t>(datagram).first(covered));
  for (std::size_t i = 0; i < 4; ++i) {
    datagram[covered + i] = static_cast<std::uint8_t>(crc >> (8 * i));
  }
  return true;
}

}  // namespace trigait::fuzz
