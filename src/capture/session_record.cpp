#include "capture/session_record.h"

#include <cstring>

#include "capture/crc32c.h"
#include "util/error.h"

namespace facecap {
namespace {

template <typename T>
void Put(std::uint8_t*& p, T value) {
  using U = std::make_unsigned_t<T>;
  auto u = static_cast<U>(value);
  for (std::size_t k = 0; k < sizeof(T); ++k) {
    *p++ = static_cast<std::uint8_t>(u & 0xFFU);
    u = static_cast<U>(u >> 8);
  }
}

template <typename T>
T Get(const std::uint8_t*& p) {
  using U = std::make_unsigned_t<T>;
  U u = 0;
  for (std::size_t k = 0; k < sizeof(T); ++k) u |= static_cast<U>(static_cast<U>(p[k]) << (8 * k));
  p += sizeof(T);
  return static_cast<T>(u);
}

bool ValidCamera(const SessionRecord::Camera& c) {
  if (static_cast<unsigned>(c.format) > static_cast<unsigned>(PixelFormat::kGrey)) return false;
  if (c.width == 0 || c.height == 0 || c.width > 16384 || c.height > 16384) return false;
  if (std::uint64_t{c.stride} < std::uint64_t{c.width} * BytesPerPixel(c.format)) return false;
  return std::uint64_t{c.stride} * c.height == c.bytes;
}

}  // namespace

const std::array<std::uint8_t, SessionRecord::kFileHeaderBytes> SessionRecord::kDataFileHeader = {
    'F', 'C', 'F', 'R', 'A', 'M', 'E', 'S', 1, 0, 0, 0, 0, 0, 0, 0};
const std::array<std::uint8_t, SessionRecord::kFileHeaderBytes> SessionRecord::kIndexFileHeader = {
    'F', 'C', 'I', 'N', 'D', 'E', 'X', 0, 1, 0, 0, 0, 0, 0, 0, 0};

SessionRecord::Header SessionRecord::HeaderFor(const StereoFrame& frame) {
  Header h;
  h.sequence = frame.sequence;
  const CameraFrame* cams[2] = {&frame.left, &frame.right};
  std::uint32_t crc = 0;
  for (int k = 0; k < 2; ++k) {
    const Image& im = cams[k]->image;
    Camera& c = h.cameras[k];
    c.timestamp_ns = cams[k]->timestamp_ns;
    c.sequence = cams[k]->sequence;
    c.width = static_cast<std::uint32_t>(im.width);
    c.height = static_cast<std::uint32_t>(im.height);
    c.stride = static_cast<std::uint32_t>(im.stride);
    c.format = im.format;
    c.bytes = static_cast<std::uint32_t>(im.data.size());
    if (!ValidCamera(c)) {
      throw InputError("session record: the " + std::string(k == 0 ? "left" : "right") + " image of frame " +
                       std::to_string(frame.sequence) + " is empty or inconsistent (width, height, stride, data size)");
    }
    crc = Crc32c(im.data.data(), im.data.size(), crc);
  }
  h.payload_crc = crc;
  return h;
}

void SessionRecord::Encode(const Header& h, std::uint8_t out[kHeaderBytes]) {
  std::uint8_t* p = out;
  Put<std::uint32_t>(p, kMagic);
  Put<std::uint16_t>(p, static_cast<std::uint16_t>(kVersion));
  Put<std::uint16_t>(p, static_cast<std::uint16_t>(kHeaderBytes));
  Put<std::uint64_t>(p, h.sequence);
  for (const Camera& c : h.cameras) {
    Put<std::int64_t>(p, c.timestamp_ns);
    Put<std::uint64_t>(p, c.sequence);
    Put<std::uint32_t>(p, c.width);
    Put<std::uint32_t>(p, c.height);
    Put<std::uint32_t>(p, c.stride);
    Put<std::uint32_t>(p, static_cast<std::uint32_t>(c.format));
    Put<std::uint32_t>(p, c.bytes);
  }
  Put<std::uint32_t>(p, h.payload_crc);
  Put<std::uint32_t>(p, Crc32c(out, kHeaderBytes - 4));
}

std::optional<SessionRecord::Header> SessionRecord::Decode(const std::uint8_t in[kHeaderBytes]) {
  const std::uint8_t* p = in;
  if (Get<std::uint32_t>(p) != kMagic) return std::nullopt;
  const std::uint8_t* crc_at = in + kHeaderBytes - 4;
  if (Get<std::uint32_t>(crc_at) != Crc32c(in, kHeaderBytes - 4)) return std::nullopt;
  if (Get<std::uint16_t>(p) != kVersion || Get<std::uint16_t>(p) != kHeaderBytes) return std::nullopt;
  Header h;
  h.sequence = Get<std::uint64_t>(p);
  for (Camera& c : h.cameras) {
    c.timestamp_ns = Get<std::int64_t>(p);
    c.sequence = Get<std::uint64_t>(p);
    c.width = Get<std::uint32_t>(p);
    c.height = Get<std::uint32_t>(p);
    c.stride = Get<std::uint32_t>(p);
    const auto format = Get<std::uint32_t>(p);
    if (format > static_cast<std::uint32_t>(PixelFormat::kGrey)) return std::nullopt;
    c.format = static_cast<PixelFormat>(format);
    c.bytes = Get<std::uint32_t>(p);
    if (!ValidCamera(c)) return std::nullopt;
  }
  h.payload_crc = Get<std::uint32_t>(p);
  return h;
}

void SessionRecord::EncodeIndex(const IndexEntry& e, std::uint8_t out[kIndexEntryBytes]) {
  std::uint8_t* p = out;
  Put<std::uint64_t>(p, e.offset);
  Put<std::uint64_t>(p, e.sequence);
  Put<std::int64_t>(p, e.timestamp_ns);
  Put<std::uint32_t>(p, e.record_bytes);
  Put<std::uint32_t>(p, Crc32c(out, kIndexEntryBytes - 4));
}

std::optional<SessionRecord::IndexEntry> SessionRecord::DecodeIndex(const std::uint8_t in[kIndexEntryBytes]) {
  const std::uint8_t* crc_at = in + kIndexEntryBytes - 4;
  if (Get<std::uint32_t>(crc_at) != Crc32c(in, kIndexEntryBytes - 4)) return std::nullopt;
  const std::uint8_t* p = in;
  IndexEntry e;
  e.offset = Get<std::uint64_t>(p);
  e.sequence = Get<std::uint64_t>(p);
  e.timestamp_ns = Get<std::int64_t>(p);
  e.record_bytes = Get<std::uint32_t>(p);
  return e;
}

}  // namespace facecap
