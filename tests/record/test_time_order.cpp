// record::TimeOrderCheck: one sensor's stamps must increase strictly; the
// first one out of order or repeated is refused on one line that names the
// sensor, the sample's index among that sensor's samples, and both stamps.
#include <gtest/gtest.h>

#include "record/time_order.hpp"

using namespace imulab;
using imulab::record::TimeOrderCheck;
using imulab::devices::SensorId;

namespace {

bool one_line(const std::string& s) { return !s.empty() && s.find('\n') == std::string::npos; }

}  // namespace

TEST(TimeOrder, IncreasingStampsAreTakenAndCounted) {
  TimeOrderCheck c(SensorId::Accel);
  // Any first stamp is fine (a recording's clock need not start at 0, may
  // even be negative relative to an epoch); then one nanosecond is enough.
  for (const int64_t t : {-5, 0, 1, 2, 1'000'000'000, 1'000'000'001}) EXPECT_TRUE(c.next(Nanos(t)).ok()) << t;
  EXPECT_EQ(c.count(), 6u);
}

TEST(TimeOrder, StampBeforeThePreviousIsRefusedNamingBoth) {
  TimeOrderCheck c(SensorId::Gyro);
  for (int i = 0; i < 501; ++i) ASSERT_TRUE(c.next(Nanos(int64_t{10'000'000} * i)).ok());
  // Sample 501 at 4.99 s after sample 500 at 5.00 s.
  const Status s = c.next(Nanos(4'990'000'000));
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().kind, ErrorKind::InvalidArgument);
  EXPECT_EQ(s.error().message,
            "gyroscope sample 501 (t = 4.990000 s) is before sample 500 (t = 5.000000 s): time stamps out of order");
  EXPECT_TRUE(one_line(s.error().message));
}

TEST(TimeOrder, RepeatedStampIsRefusedAsDuplicated) {
  TimeOrderCheck c(SensorId::Mag);
  ASSERT_TRUE(c.next(Nanos(100)).ok());
  ASSERT_TRUE(c.next(Nanos(7'000'000'000)).ok());
  const Status s = c.next(Nanos(7'000'000'000));
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().message, "magnetometer sample 2 (t = 7.000000 s) has the same time as sample 1: a duplicated sample");
}

TEST(TimeOrder, OneNanosecondApartIsNotADuplicate) {
  // 1e9 s + 1 ns and 1e9 s are equal in double seconds (53-bit mantissa):
  // the check compares the recorded integers, so these are in order and
  // their reverse is out of order, not a duplicate.
  const Nanos t0(int64_t{1'000'000'000} * 1'000'000'000);
  TimeOrderCheck up(SensorId::Accel);
  ASSERT_TRUE(up.next(t0).ok());
  EXPECT_TRUE(up.next(t0 + Nanos(1)).ok());
  TimeOrderCheck down(SensorId::Accel);
  ASSERT_TRUE(down.next(t0 + Nanos(1)).ok());
  const Status s = down.next(t0);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("is before sample 0"), std::string::npos) << s.error().message;
}

TEST(TimeOrder, ARefusedStampIsNotTaken) {
  // A caller that goes on after an error (to report more than the first)
  // is checked against the last good stamp, and the index does not move.
  TimeOrderCheck c(SensorId::Accel);
  ASSERT_TRUE(c.next(Nanos(10)).ok());
  ASSERT_TRUE(c.next(Nanos(20)).ok());
  EXPECT_FALSE(c.next(Nanos(15)).ok());
  EXPECT_EQ(c.count(), 2u);
  EXPECT_FALSE(c.next(Nanos(20)).ok());
  EXPECT_TRUE(c.next(Nanos(21)).ok());
  EXPECT_EQ(c.count(), 3u);
}
