// CRC-32C (Castagnoli), as TFRecord uses it for its length and payload checksums.
#pragma once

#include <cstddef>
#include <cstdint>

namespace dmcf::data {

// Continues a CRC over data: crc32c_extend(crc32c_extend(0, a), b) == crc32c(a + b).
std::uint32_t crc32c_extend(std::uint32_t crc, const void* data, std::size_t size);

// The table-driven version, used where the CPU lacks SSE4.2 (and tested against the fast one everywhere).
std::uint32_t crc32c_extend_portable(std::uint32_t crc, const void* data, std::size_t size);

inline std::uint32_t crc32c(const void* data, std::size_t size) { return crc32c_extend(0, data, size); }

// TFRecord stores CRCs rotated and offset so that a CRC of data containing CRCs stays well distributed.
inline std::uint32_t crc32c_mask(std::uint32_t crc) { return ((crc >> 15) | (crc << 17)) + 0xa282ead8u; }

// True when the SSE4.2 instruction computes the CRC (decided at compile time by -march).
bool crc32c_hardware();

}  // namespace dmcf::data
