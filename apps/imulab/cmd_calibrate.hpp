// imulab calibrate: what its files share. cmd_calibrate.cpp has the
// command line, the fits and their output; cmd_calibrate_live.cpp collects
// the data live — the emulator's virtual rig, or the guided procedure with
// a person (or, on the emulator, an emulated operator) at the board.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "calib/accel_calibration.hpp"
#include "calib/gyro_calibration.hpp"
#include "calib/mag_calibration.hpp"
#include "core/result.hpp"
#include "session.hpp"

namespace imulab::app::calibrate {

struct Options {
  BusOptions bus;
  std::string sensor;           // accel | mag | gyro | all
  std::string method = "best";  // best | thesis | reference
  std::string from;             // CSV, or a recording (.imrec)
  std::string format = "csv";   // csv | sisfall (ADXL345 columns) | sisfall-mma8451q
  std::string unit;             // CSV unit
  double gain = 0.0;
  std::string columns;          // "2,3,4"
  std::string time_column;
  std::optional<double> rate_hz;  // CSV without a time column: its sample rate
  std::optional<double> expected_field_uT;
  bool guided = false;          // always on hardware
  std::optional<double> duration_s;  // gyro: the hold (default 300 s); mag guided: the longest turn (600 s)
  int sim_shake = 0;            // emulator: the operator or rig shakes the board during this pose (1-based)
  std::string out;
  bool json = false;
};

inline constexpr double kGyroDefaultDuration_s = 300.0;  // the die warms 3.2 °C of its 5 °C (τ 300 s)
inline constexpr double kMagGuidedDefaultDuration_s = 600.0;

// Static poses for the accelerometer fits. `references_known`: each pose's
// reference_mps2 is the specific force its known attitude gives (rig
// script, or the pose asked for on a fixture); otherwise only the means
// are meaningful.
struct AccelInput {
  std::string chip_id;
  double gravity_mps2 = 9.80665;
  std::vector<calib::AccelSample> samples;  // when the poses are still to be found by rest detection
  std::vector<calib::ReferencePose> poses;
  bool references_known = false;
};

struct MagInput {
  std::string chip_id;
  std::vector<Vec3> samples_uT;
  calib::MagFitOptions fit;
};

struct GyroInput {
  std::string chip_id;
  std::vector<calib::GyroRateSample> samples;
  calib::GyroCalibrationOptions fit;
};

// A procedure the operator ended (Ctrl-C, end of input): not a failure of
// the chips or the fit; nothing is written, exit status 1.
Error stopped(const std::string& what_was_collected);
bool is_stopped(const Error& e);

// The live procedures (rig on the emulator, else guided). The session's
// bus is the emulator's or the hardware's; `o.guided` asks for the guided
// procedure on the emulator too.
Result<AccelInput> live_accel(Session& s, const Options& o);
Result<MagInput> live_mag(Session& s, const Options& o);
Result<GyroInput> live_gyro(Session& s, const Options& o);

// The six faces in the thesis's order (SPEC §2 Table 3 columns): X+ X− Y+
// Y− Z+ Z−, the board axis that points up.
std::vector<std::pair<std::string, Vec3>> six_faces();

}  // namespace imulab::app::calibrate
