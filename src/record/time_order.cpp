#include "record/time_order.hpp"

#include <fmt/format.h>

namespace imulab::record {

Status TimeOrderCheck::next(Nanos t) {
  // Compared as integer nanoseconds, as recorded (FORMAT.md): no rounding
  // through seconds can make two distinct stamps equal or reorder them.
  if (count_ > 0 && t <= last_) {
    const char* name = devices::sensor_name(sensor_);
    if (t < last_)
      return make_error(ErrorKind::InvalidArgument,
                        fmt::format("{} sample {} (t = {:.6f} s) is before sample {} (t = {:.6f} s): time stamps out "
                                    "of order",
                                    name, count_, to_seconds(t), count_ - 1, to_seconds(last_)));
    return make_error(ErrorKind::InvalidArgument,
                      fmt::format("{} sample {} (t = {:.6f} s) has the same time as sample {}: a duplicated sample",
                                  name, count_, to_seconds(t), count_ - 1));
  }
  last_ = t;
  ++count_;
  return {};
}

}  // namespace imulab::record
