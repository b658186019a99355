// How the Processor's estimate is shown and stored, in one place for every
// command (angles, run, record --angles-out, replay): a text line of the
// values or of the angles, or one JSON object whose numbers are printed
// round-trip exact (nlohmann's shortest representation that reads back to
// the same double), so two runs can be compared byte for byte.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "core/time.hpp"
#include "processing/processor.hpp"

namespace imulab::processing {

enum class LineFormat {
  Values,  // t_s | accel m/s² | field µT | rate °/s (calibrated)
  Angles,  // t_s | tilt x, y | heading, rotated | gyro angles x, y, z  state
  Json,    // estimate_json, one object a line
};

// The column header of a text format ("" for Json), ending in '\n'.
std::string line_header(LineFormat format, Method method);
// One line, ending in '\n'; text lines show the estimate's time.
std::string format_line(LineFormat format, const Estimate& e, Method method);
// The angles text line with another time in the first column (imulab angles
// shows the loop's time, i × period).
std::string angles_text_line(double t_s, const Estimate& e);

// {"method", "roll_deg" | "angle_x_deg", "pitch_deg" | "angle_y_deg",
//  "heading_deg", "rotated_deg", "gyro_angle_deg" [x, y, z], "gyro_state"};
// an absent value is null.
nlohmann::json angles_json(const Estimate& e, Method method);
// angles_json plus "t_s", "sensor" (of the last sample), the calibrated
// values "accel_mps2", "mag_uT", "gyro_rad_s" ([x, y, z]), "temperature_c"
// and, with a fusion filter, "fused" (fused_json and the Estimate's
// "roll_deg", "pitch_deg", "heading_deg" of it).
nlohmann::json estimate_json(const Estimate& e, Method method);
// {"q_wxyz": board -> ENU, scalar first, "gyro_bias_rad_s", "flags": [names]}.
nlohmann::json fused_json(const fusion::Estimate& fused);

// When to show a line: at the first sample, then whenever a sample's time
// has reached the previous line's time + `every` (sample time, not wall
// time, so a replay shows the same lines); `every` = 0: at every sample.
class LineSchedule {
 public:
  explicit LineSchedule(Nanos every) : every_(every) {}
  bool due(Nanos t);

 private:
  Nanos every_;
  Nanos next_{0};
  bool started_ = false;
};

}  // namespace imulab::processing
