// CRC-32C (Castagnoli polynomial 0x1EDC6F41, reflected 0x82F63B78; as iSCSI, ext4 and
// Btrfs use) for the integrity checks of session records. Uses the SSE4.2 CRC32 instruction
// when the CPU has it (~10 GB/s, so checking a 640x480 stereo pair costs ~0.1 ms), else a
// portable slicing-by-8 table (~2 GB/s). Both give identical results.
#pragma once

#include <cstddef>
#include <cstdint>

namespace facecap {

// Continues a running CRC: Crc32c(b, nb, Crc32c(a, na)) == CRC of a followed by b. Start with 0.
std::uint32_t Crc32c(const void* data, std::size_t size, std::uint32_t crc = 0);

// The portable path alone (for tests comparing both paths).
std::uint32_t Crc32cPortable(const void* data, std::size_t size, std::uint32_t crc = 0);

}  // namespace facecap
