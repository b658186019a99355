// --wmm LAT,LON[,HEIGHT_M[,YEAR]] (sim::parse_wmm_site): the ranges of the
// emulator's [site] for the place, WMM2025's specified heights and years.
#include <gtest/gtest.h>

#include "sim/wmm/wmm.hpp"

using namespace imulab;
using namespace imulab::sim;

namespace {

void expect_refused(const std::string& text, const std::string& says) {
  const auto r = parse_wmm_site(text);
  ASSERT_FALSE(r.ok()) << text;
  EXPECT_EQ(r.error().kind, ErrorKind::InvalidArgument);
  EXPECT_EQ(r.error().message.rfind("--wmm '" + text + "' ", 0), 0u) << r.error().message;
  EXPECT_NE(r.error().message.find(says), std::string::npos) << r.error().message;
  EXPECT_EQ(r.error().message.find('\n'), std::string::npos);
}

}  // namespace

TEST(WmmSite, PlaceHeightAndYear) {
  const auto s = parse_wmm_site("40.412222,-1.106389,915,2026.0");
  ASSERT_TRUE(s.ok()) << s.error().to_string();
  EXPECT_EQ(s->latitude_deg, 40.412222);
  EXPECT_EQ(s->longitude_deg, -1.106389);
  EXPECT_EQ(s->height_m, 915.0);
  EXPECT_EQ(s->decimal_year, 2026.0);
  // Height and year are optional: 0 m, and no year (the caller's "now").
  const auto place = parse_wmm_site("64.15, -21.94");
  ASSERT_TRUE(place.ok()) << place.error().to_string();
  EXPECT_EQ(place->height_m, 0.0);
  EXPECT_FALSE(place->decimal_year.has_value());
  // The edges: both poles, the longitudes the [site] takes, -1 km and 850 km, the model's first and last day.
  EXPECT_TRUE(parse_wmm_site("90,-180,-1000,2025.0").ok());
  EXPECT_TRUE(parse_wmm_site("-90,360,850000,2030.0").ok());
}

TEST(WmmSite, OutsideTheModelOrMalformedIsRefused) {
  expect_refused("90.01,0", "latitude must be in [-90, 90]");
  expect_refused("-91,0", "latitude must be in [-90, 90]");
  expect_refused("0,-180.5", "longitude must be in [-180, 360]");
  expect_refused("0,361", "longitude must be in [-180, 360]");
  expect_refused("0,0,-1001", "height must be in [-1000, 850000] m");
  expect_refused("0,0,850001", "height must be in [-1000, 850000] m");
  // The thesis's 2016 (its Teruel declination) is before WMM2025.
  expect_refused("40.41,-1.11,915,2016.4", "year 2016.4 is outside WMM2025's validity, 2025.0 to 2030.0");
  expect_refused("40.41,-1.11,915,2030.01", "outside WMM2025's validity");
  for (const std::string t : {"40.41", "1,2,3,4,5", "", "40.41,", "40.41,,915", "40.41,x", "nan,0", "0,inf"})
    expect_refused(t, "must be LAT,LON[,HEIGHT_M[,YEAR]]");
}
