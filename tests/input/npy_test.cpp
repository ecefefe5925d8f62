// input::parse_npy: every accepted dtype in both byte orders and every format version read back
// exactly; files written the way numpy.save writes them (numpy/lib/format.py: the header dict,
// padded with spaces to a multiple of 64 bytes, ended by a newline); and the refusals.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "input/npy.h"
#include "ir/error.h"
#include "tests/npy_header.h"
#include "tests/testing.h"

namespace {

using testing_helpers::message_of;
using testing_helpers::npy_header;

// The bytes of `values` as `bytes`-wide elements in the given order, from their bit patterns.
std::string data_of(const std::vector<uint64_t>& bits, size_t bytes, bool big_endian) {
  std::string out;
  for (uint64_t b : bits)
    for (size_t k = 0; k < bytes; ++k) {
      const size_t shift = 8 * (big_endian ? bytes - 1 - k : k);
      out += static_cast<char>((b >> shift) & 0xff);
    }
  return out;
}

uint64_t f32_bits(float f) {
  uint32_t b;
  std::memcpy(&b, &f, 4);
  return b;
}

uint64_t f64_bits(double f) {
  uint64_t b;
  std::memcpy(&b, &f, 8);
  return b;
}

ir::Tensor parse(const std::string& bytes) { return input::parse_npy(bytes, "x.npy"); }

}  // namespace

TEST(Npy, ReadsBoolAndOneByteIntegers) {
  const ir::Tensor b = parse(npy_header("|b1", "(2, 2)") + data_of({1, 0, 0, 1}, 1, false));
  EXPECT_EQ(b.shape, (ir::Shape{2, 2}));
  EXPECT_EQ(b.data, (std::vector<double>{1, 0, 0, 1}));
  const ir::Tensor u = parse(npy_header("|u1", "(3,)") + data_of({0, 200, 255}, 1, false));
  EXPECT_EQ(u.data, (std::vector<double>{0, 200, 255}));
  const ir::Tensor i = parse(npy_header("|i1", "(3,)") + data_of({0x80, 0xff, 0x7f}, 1, false));
  EXPECT_EQ(i.data, (std::vector<double>{-128, -1, 127}));
}

TEST(Npy, ReadsWiderIntegersInBothByteOrders) {
  for (bool big : {false, true}) {
    const std::string order = big ? ">" : "<";
    const ir::Tensor i2 =
        parse(npy_header(order + "i2", "(3,)") + data_of({0x8000, 0xffff, 0x1234}, 2, big));
    EXPECT_EQ(i2.data, (std::vector<double>{-32768, -1, 0x1234})) << order;
    const ir::Tensor i4 =
        parse(npy_header(order + "i4", "(2,)") + data_of({0x80000000u, 7}, 4, big));
    EXPECT_EQ(i4.data, (std::vector<double>{-2147483648.0, 7})) << order;
    const ir::Tensor i8 = parse(npy_header(order + "i8", "(2,)") +
                                data_of({~uint64_t{0}, uint64_t{1} << 53}, 8, big));
    EXPECT_EQ(i8.data, (std::vector<double>{-1, 9007199254740992.0})) << order;
  }
}

TEST(Npy, ReadsFloatsInBothByteOrders) {
  for (bool big : {false, true}) {
    const std::string order = big ? ">" : "<";
    // f2: 1.0 = 0x3c00, -2.5 = 0xc100, the smallest subnormal 2^-24 = 0x0001.
    const ir::Tensor f2 =
        parse(npy_header(order + "f2", "(3,)") + data_of({0x3c00, 0xc100, 0x0001}, 2, big));
    EXPECT_EQ(f2.data, (std::vector<double>{1.0, -2.5, 0x1.0p-24})) << order;
    const ir::Tensor f4 = parse(npy_header(order + "f4", "(2,)") +
                                data_of({f32_bits(0.1f), f32_bits(-3.0f)}, 4, big));
    EXPECT_EQ(f4.data, (std::vector<double>{static_cast<double>(0.1f), -3.0})) << order;
    const ir::Tensor f8 = parse(npy_header(order + "f8", "(2, 1)") +
                                data_of({f64_bits(0.1), f64_bits(1e300)}, 8, big));
    EXPECT_EQ(f8.data, (std::vector<double>{0.1, 1e300})) << order;
    EXPECT_EQ(f8.shape, (ir::Shape{2, 1}));
  }
}

TEST(Npy, ReadsFormatVersionsOneTwoAndThree) {
  for (int major : {1, 2, 3}) {
    const ir::Tensor t = parse(npy_header("<i4", "(2,)", major) + data_of({5, 6}, 4, false));
    EXPECT_EQ(t.data, (std::vector<double>{5, 6})) << "version " << major;
  }
}

TEST(Npy, ReadsAScalarAndAnEmptyArray) {
  EXPECT_EQ(parse(npy_header("<f8", "()") + data_of({f64_bits(2.5)}, 8, false)).data,
            (std::vector<double>{2.5}));
  const ir::Tensor empty = parse(npy_header("<f4", "(0, 3)"));
  EXPECT_EQ(empty.shape, (ir::Shape{0, 3}));
  EXPECT_TRUE(empty.data.empty());
}

TEST(Npy, RefusesFortranOrder) {
  const std::string m =
      message_of([] { parse(npy_header("<f4", "(2, 2)", 1, true) + std::string(16, '\0')); });
  EXPECT_CONTAINS(m, "Fortran order");
}

TEST(Npy, RefusesTruncatedDataBeforeAllocating) {
  const std::string m = message_of([] {
    parse(npy_header("<f4", "(100000000000,)") + std::string(8, '\0'));
  });
  EXPECT_CONTAINS(m, "truncated");
  EXPECT_CONTAINS(m, "x.npy");
}

TEST(Npy, RefusesExtraDataBytes) {
  EXPECT_CONTAINS(message_of([] { parse(npy_header("<i4", "(1,)") + std::string(5, '\0')); }),
                  "extra bytes");
}

TEST(Npy, RefusesATruncatedHeader) {
  const std::string whole = npy_header("<i4", "(1,)");
  EXPECT_CONTAINS(message_of([&] { parse(whole.substr(0, 40)); }), "truncated");
  EXPECT_CONTAINS(message_of([&] { parse(whole.substr(0, 9)); }), "truncated");
}

TEST(Npy, RefusesAnotherMagicOrVersion) {
  EXPECT_CONTAINS(message_of([] { parse("PK\x03\x04 not numpy at all"); }), "not a NumPy");
  std::string v4 = npy_header("<i4", "(1,)") + data_of({1}, 4, false);
  v4[6] = 4;
  EXPECT_CONTAINS(message_of([&] { parse(v4); }), "version 4.0");
}

TEST(Npy, RefusesUnsupportedDtypesNamingThem) {
  for (const char* descr : {"<c8", "<u2", "|O", "=f4", "|f4"}) {
    const std::string m =
        message_of([&] { parse(npy_header(descr, "(1,)") + std::string(8, '\0')); });
    EXPECT_CONTAINS(m, std::string("'") + descr + "'");
  }
}

TEST(Npy, RefusesAMalformedHeader) {
  std::string no_newline = npy_header("<i4", "(1,)");
  no_newline[no_newline.size() - 1] = ' ';
  EXPECT_CONTAINS(message_of([&] { parse(no_newline + data_of({1}, 4, false)); }), "newline");
  std::string no_shape = "{'descr': '<i4', 'fortran_order': False}";
  no_shape.resize(117, ' ');
  no_shape += '\n';
  const std::string file = std::string("\x93NUMPY\x01\x00", 8) + static_cast<char>(118) + '\0' +
                           no_shape + data_of({1}, 4, false);
  EXPECT_CONTAINS(message_of([&] { parse(file); }), "'shape'");
  EXPECT_CONTAINS(message_of([] { parse(npy_header("<i4", "(-1,)")); }), "shape");
}

TEST(Npy, RefusesAnInt64BeyondTwoToThe53) {
  const std::string m = message_of([] {
    parse(npy_header("<i8", "(1,)") + data_of({(uint64_t{1} << 53) + 1}, 8, false));
  });
  EXPECT_CONTAINS(m, "2^53");
}

TEST(Npy, ReadNpyNamesAFileThatCannotBeOpened) {
  EXPECT_CONTAINS(message_of([] { input::read_npy("/nonexistent/x.npy"); }), "/nonexistent/x.npy");
}
