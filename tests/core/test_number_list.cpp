// split_fields / parse_finite_number / parse_integer / parse_number_list:
// what every command-line spec parser (sim, wmm, adxl345, calib) accepts
// as a number and what it refuses.
#include <gtest/gtest.h>

#include <limits>

#include "core/number_list.hpp"

using namespace imulab;

TEST(NumberList, FieldsAreSplitOnTheDelimiterAndTrimmedOfBlanks) {
  const auto f = split_fields(" z ,\t40, 12 ");
  ASSERT_EQ(f.size(), 3u);
  EXPECT_EQ(f[0], "z");
  EXPECT_EQ(f[1], "40");
  EXPECT_EQ(f[2], "12");
  // Empty fields are kept, so "1,,2" and "1,2," are not taken for two numbers.
  EXPECT_EQ(split_fields("").size(), 1u);
  EXPECT_EQ(split_fields("1,,2").size(), 3u);
  EXPECT_EQ(split_fields("1,2,").size(), 3u);
  EXPECT_EQ(split_fields("1;2", ';').size(), 2u);
}

TEST(NumberList, FiniteDecimalNumbersOnly) {
  EXPECT_EQ(parse_finite_number("-1.5"), -1.5);
  EXPECT_EQ(parse_finite_number("+2"), 2.0);
  EXPECT_EQ(parse_finite_number("1e3"), 1000.0);
  EXPECT_EQ(parse_finite_number(".5"), 0.5);
  for (const char* bad : {"", "+", "-", "1.5x", "x1", "0x10", "nan", "inf", "-inf", "1e999", "+-1", "++1", "1 2"})
    EXPECT_FALSE(parse_finite_number(bad).has_value()) << bad;
}

TEST(NumberList, IntegersAreWholeAndWithinInt64) {
  EXPECT_EQ(parse_integer("-128"), -128);
  EXPECT_EQ(parse_integer("+7"), 7);
  EXPECT_EQ(parse_integer("9223372036854775807"), std::numeric_limits<int64_t>::max());
  for (const char* bad : {"", "1.0", "1e2", "9223372036854775808", "0x7F", "7 ", "+-7"})
    EXPECT_FALSE(parse_integer(bad).has_value()) << bad;
}

TEST(NumberList, AListIsRefusedWhenAnyFieldIsNotANumber) {
  const auto v = parse_number_list("40.41, -1.11,915");
  ASSERT_TRUE(v.has_value());
  EXPECT_EQ(*v, (std::vector<double>{40.41, -1.11, 915.0}));
  EXPECT_FALSE(parse_number_list("1,2,").has_value());
  EXPECT_FALSE(parse_number_list("1,two").has_value());
  EXPECT_FALSE(parse_number_list("").has_value());
}
