// CRC-32C (capture/crc32c.h): the known check values, and the hardware and portable paths agreeing.
#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

#include "capture/crc32c.h"

namespace facecap {
namespace {

TEST(Crc32c, KnownValues) {
  EXPECT_EQ(Crc32c("123456789", 9), 0xE3069283U);  // the standard check value
  EXPECT_EQ(Crc32c("", 0), 0U);
  const std::string s = "The quick brown fox jumps over the lazy dog";
  EXPECT_EQ(Crc32c(s.data(), s.size()), 0x22620404U);
  EXPECT_EQ(Crc32c(s.data() + 10, s.size() - 10, Crc32c(s.data(), 10)), 0x22620404U);
}

TEST(Crc32c, HardwareAndPortablePathsAgree) {
  std::vector<std::uint8_t> data(4099);
  std::uint32_t x = 12345;
  for (auto& b : data) b = static_cast<std::uint8_t>((x = x * 1103515245U + 12345U) >> 24);
  for (std::size_t offset : {0, 1, 3, 7}) {
    for (std::size_t size : {0, 1, 7, 8, 9, 63, 64, 4000}) {
      EXPECT_EQ(Crc32c(data.data() + offset, size), Crc32cPortable(data.data() + offset, size))
          << offset << " " << size;
    }
  }
}

}  // namespace
}  // namespace facecap
