#pragma once
// A 256-bit binary descriptor (ORB's 32 bytes) packed into four 64-bit words, so that a Hamming
// distance is four XORs and popcounts. Byte i of the descriptor is bits 8*(i % 8) .. of word i / 8
// (little-endian packing of the bytes as they are stored).
#include <array>
#include <cstdint>
#include <cstring>

#include "core/popcount.h"  // SP_POPCOUNT_CLONES, for the callers that loop over distances

namespace sp {

inline constexpr int kDescriptorBytes = 32;
inline constexpr int kDescriptorBits = 8 * kDescriptorBytes;

using PackedDescriptor = std::array<std::uint64_t, 4>;

inline PackedDescriptor pack_descriptor(const std::uint8_t* bytes) {
  PackedDescriptor packed;
  std::memcpy(packed.data(), bytes, kDescriptorBytes);
  return packed;
}

inline void unpack_descriptor(const PackedDescriptor& packed, std::uint8_t* bytes) {
  std::memcpy(bytes, packed.data(), kDescriptorBytes);
}

inline int hamming_distance(const PackedDescriptor& a, const PackedDescriptor& b) {
  return __builtin_popcountll(a[0] ^ b[0]) + __builtin_popcountll(a[1] ^ b[1]) + __builtin_popcountll(a[2] ^ b[2]) +
         __builtin_popcountll(a[3] ^ b[3]);
}

inline bool descriptor_bit(const PackedDescriptor& d, int bit) { return (d[bit / 64] >> (bit % 64)) & 1U; }

}  // namespace sp
