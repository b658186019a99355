// Calibration inputs from a recording made by `imulab record`
// (src/record/FORMAT.md): each sensor's samples as the fits take them (SI,
// chip axes), the chips' IDs from the header for the calibration file, and
// — for a recording of the emulated stick — the site's gravity and Earth
// field from its scenario, the truth the fits are checked against.
// Target imulab_calib_record (calib + record + sim), so that imulab_calib
// itself keeps depending on core and estimation only.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "calib/accel_calibration.hpp"
#include "calib/gyro_calibration.hpp"
#include "core/result.hpp"
#include "core/vec.hpp"

namespace imulab::calib {

struct RecordingInputs {
  std::string path;
  std::vector<AccelSample> accel;    // m/s²
  std::vector<Vec3> mag_uT;          // overflowed samples (kOverflow, NaN axes) left out
  std::vector<GyroRateSample> gyro;  // samples without a die temperature left out
  size_t mag_skipped = 0, gyro_skipped = 0;
  // Samples the driver flagged saturated (an axis at the end of its range:
  // the value is the range's end, not the quantity), left out of accel and
  // gyro: a fit through them is pulled towards the clip.
  size_t accel_saturated = 0, gyro_saturated = 0;
  // "ADXL345 DEVID=0xE5", "HMC5883L ID=H43", "ITG-3200 WHO_AM_I=0x68"; "" when
  // the header does not list the chip.
  std::string accel_chip_id, mag_chip_id, gyro_chip_id;
  // Emulated recordings: the scenario's site (WGS84 normal gravity, WMM2025).
  std::optional<double> gravity_mps2;
  std::optional<double> field_uT, horizontal_field_uT;
  // Non-empty when the file was cut or damaged (every readable block is used).
  std::string recovery;
};

// Errors: the file cannot be read or is not a recording (the reader's
// message: file and byte offset), or its emulator scenario does not parse.
Result<RecordingInputs> load_recording_inputs(const std::string& path);

// Whether the file begins with the recording magic (FORMAT.md §2); false
// for anything else, including a file that cannot be read.
bool is_recording_file(const std::string& path);

// The calibration file's chip_id from a part name and its identification
// bytes in hex ("E5", "483433", "68"), as the recording header and the
// probe give them.
std::string chip_id_text(const std::string& part, const std::string& id_hex);

}  // namespace imulab::calib
