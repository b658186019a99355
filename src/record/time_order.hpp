// The order of one sensor's time stamps, checked where a recording is read
// for an analysis (calibration from a recording, allan, study --from): time
// that goes back or stands still is a broken or edited file, and every
// analysis that takes the samples in file order (rest detection, time
// windows, the overlapping Allan estimator's one sample per τ0) would give
// a wrong answer from it rather than an error. Fed sample by sample, so a
// caller that streams a recording (RecordingReader::scan) keeps no stamps.
#pragma once

#include <cstddef>

#include "core/result.hpp"
#include "core/time.hpp"
#include "devices/sample.hpp"

namespace imulab::record {

class TimeOrderCheck {
 public:
  explicit TimeOrderCheck(devices::SensorId sensor) : sensor_(sensor) {}

  // The next sample's stamp. Its index is the number of stamps fed before
  // it (0-based, among this sensor's samples: what allan and calibrate
  // name). Error (InvalidArgument, one line) when it is not strictly after
  // the previous stamp:
  //   "gyroscope sample 501 (t = 5.010000 s) is before sample 500
  //    (t = 5.020000 s): time stamps out of order"
  //   "gyroscope sample 701 (t = 7.000000 s) has the same time as sample 700:
  //    a duplicated sample"
  // A refused stamp is not taken: the check stays on the last good one.
  Status next(Nanos t);

  size_t count() const { return count_; }  // stamps accepted so far

 private:
  devices::SensorId sensor_;
  size_t count_ = 0;
  Nanos last_{0};
};

}  // namespace imulab::record
