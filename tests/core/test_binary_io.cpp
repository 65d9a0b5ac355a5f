// The binary writer and bounded reader (core/binary_io.h), which the solution file and
// the MPI ranks' results use.
#include <gtest/gtest.h>

#include <sstream>
#include <string>
#include <vector>

#include "core/binary_io.h"
#include "radray/error.h"

namespace radray {
namespace {

TEST(BinaryIo, RoundTripsThroughStringAndStream) {
  std::string bytes;
  BinaryWriter w(bytes);
  w.pod(uint32_t{7});
  w.vec(std::vector<float>{1.5f, -2.0f});
  w.str("name");
  std::ostringstream out(std::ios::binary);
  BinaryWriter ws(out);
  ws.pod(uint32_t{7});
  ws.vec(std::vector<float>{1.5f, -2.0f});
  ws.str("name");
  EXPECT_EQ(out.str(), bytes);
  EXPECT_EQ(bytes.size(), 4u + 8 + 8 + 8 + 4);

  BinaryReader r(bytes, "x");
  EXPECT_EQ(r.pod<uint32_t>(), 7u);
  std::vector<float> f;
  r.vec(f);
  EXPECT_EQ(f, (std::vector<float>{1.5f, -2.0f}));
  EXPECT_EQ(r.str(), "name");
  EXPECT_EQ(r.remaining(), 0u);

  std::istringstream in(bytes, std::ios::binary);
  BinaryReader rs(in, "x");
  EXPECT_EQ(rs.pod<uint32_t>(), 7u);
  size_t n = 0;
  EXPECT_THROW(rs.view<float>(n), Error);  // in place: bytes in memory only
}

TEST(BinaryIo, NeverReadsPastTheEnd) {
  std::string bytes;
  BinaryWriter w(bytes);
  w.pod(uint64_t{1000});  // a count larger than what follows
  w.pod(float{1.0f});
  const std::string message = "file 'a.bin' is truncated or corrupt";
  for (int source = 0; source < 2; ++source) {
    std::istringstream in(bytes, std::ios::binary);
    BinaryReader r = source == 0 ? BinaryReader(bytes, message) : BinaryReader(in, message);
    std::vector<float> f;
    try {
      r.vec(f);
      FAIL() << "no error";
    } catch (const Error& e) {
      EXPECT_STREQ(e.what(), message.c_str());
    }
  }
  BinaryReader r(std::string_view(bytes).substr(0, 5), message);
  char b[8];
  EXPECT_FALSE(r.tryBytes(b, 8));
  EXPECT_EQ(r.remaining(), 5u);
  EXPECT_THROW(r.pod<uint64_t>(), Error);
}

}  // namespace
}  // namespace radray
