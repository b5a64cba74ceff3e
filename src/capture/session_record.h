// The binary layout of a session's frames.bin and frames.idx (little-endian throughout).
//
// frames.bin = file header (16 bytes: "FCFRAMES", u32 version = 1, u32 0) followed by records:
//   record header, 96 bytes:
//     u32 magic 'FCFR' (0x52464346)   u16 version = 1   u16 header size = 96
//     u64 pair sequence
//     per camera (left, then right), 36 bytes each:
//       i64 timestamp_ns  u64 camera sequence  u32 width  u32 height  u32 stride
//       u32 pixel format (PixelFormat value)  u32 image bytes (= stride × height)
//     u32 CRC-32C of the left then the right image bytes
//     u32 CRC-32C of the preceding 92 header bytes
//   then the left image bytes, then the right image bytes (rows as in memory, `stride` apart).
// A record is self-describing: its header CRC makes a damaged header detectable and the magic
// lets a reader resynchronise after one; the payload CRC makes damaged pixels detectable.
//
// frames.idx = header (16 bytes: "FCINDEX\0", u32 version = 1, u32 0) followed by 32-byte
// entries: u64 record offset in frames.bin, u64 pair sequence, i64 pair timestamp_ns,
// u32 record size in bytes, u32 CRC-32C of the preceding 28 bytes. It is only an accelerator:
// the reader checks each entry against frames.bin and rebuilds what is missing by scanning.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>

#include "capture/frame.h"

namespace facecap {

struct SessionRecord {
  static constexpr std::size_t kFileHeaderBytes = 16;
  static constexpr std::size_t kHeaderBytes = 96;
  static constexpr std::size_t kIndexEntryBytes = 32;
  static constexpr std::uint32_t kMagic = 0x52464346U;  // "FCFR" little-endian
  static constexpr std::uint32_t kVersion = 1;
  static const std::array<std::uint8_t, kFileHeaderBytes> kDataFileHeader;
  static const std::array<std::uint8_t, kFileHeaderBytes> kIndexFileHeader;

  struct Camera {
    std::int64_t timestamp_ns = 0;
    std::uint64_t sequence = 0;
    std::uint32_t width = 0;
    std::uint32_t height = 0;
    std::uint32_t stride = 0;
    PixelFormat format = PixelFormat::kYuyv;
    std::uint32_t bytes = 0;
  };
  struct Header {
    std::uint64_t sequence = 0;
    Camera cameras[2];
    std::uint32_t payload_crc = 0;
    std::uint64_t RecordBytes() const { return kHeaderBytes + std::uint64_t{cameras[0].bytes} + cameras[1].bytes; }
  };
  struct IndexEntry {
    std::uint64_t offset = 0;
    std::uint64_t sequence = 0;
    std::int64_t timestamp_ns = 0;
    std::uint32_t record_bytes = 0;
  };

  // Header of a frame (payload CRC over both images' data included).
  static Header HeaderFor(const StereoFrame& frame);
  static void Encode(const Header& header, std::uint8_t out[kHeaderBytes]);
  // Nothing when the magic, the header CRC or the field consistency check fails.
  static std::optional<Header> Decode(const std::uint8_t in[kHeaderBytes]);
  static void EncodeIndex(const IndexEntry& entry, std::uint8_t out[kIndexEntryBytes]);
  static std::optional<IndexEntry> DecodeIndex(const std::uint8_t in[kIndexEntryBytes]);
};

}  // namespace facecap
