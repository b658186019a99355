// Calibration files: versioned, human-readable TOML (see README.md for the
// format and an example). One file may hold an accelerometer, a
// magnetometer and a gyroscope section; each carries the chip's ID, the
// method, the parameters with their standard uncertainties and the quality
// figures. Conventions are those of accel_calibration.hpp and
// mag_calibration.hpp: calibrated = M·(raw − bias), M = [diag(scale)(I+K)]⁻¹
// (or M = A⁻¹ with the full matrix of the 12-parameter fit);
// calibrated = soft_iron·(raw − hard_iron).
//
// Version 2 added the accelerometer's full sensitivity matrix (method
// least-squares-12) and the gyroscope's temperature-coefficient
// uncertainties; version 3 the gyroscope's quality figures ([gyro.quality]).
// Older files (without them) still load.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "calib/accel_calibration.hpp"
#include "calib/gyro_calibration.hpp"
#include "calib/mag_calibration.hpp"
#include "core/result.hpp"
#include "core/vec.hpp"

namespace imulab::calib {

inline constexpr int kCalibrationFormatVersion = 3;
inline constexpr int kOldestCalibrationFormatVersion = 1;

// The 12-parameter fit's model raw = A·f_board + bias (accel_calibration.hpp
// AccelReferenceCalibration): A holds scale, cross-axis and the chip's
// mounting rotation, so the corrected value A⁻¹(raw − bias) is in the BOARD
// frame. scale and misalignment_rad of the section are A's decomposition
// A = diag(scale)(I + K)·R(mounting_rotation_rad)ᵀ.
struct AccelFullMatrix {
  Mat3 sensitivity = Mat3::Identity();  // A, rows first in the file
  Mat3 sensitivity_sigma = Mat3::Zero();
  Vec3 mounting_rotation_rad = Vec3::Zero();  // rotation vector of the chip's axes on the board
  Vec3 mounting_rotation_sigma_rad = Vec3::Zero();
};

struct AccelSection {
  std::string chip_id;  // e.g. "ADXL345 DEVID=0xE5"
  std::string method;   // "six-pose" | "least-squares-9" | "least-squares-12" | "thesis-six-position"
  Vec3 bias_mps2 = Vec3::Zero();
  Vec3 bias_sigma_mps2 = Vec3::Zero();
  Vec3 scale = Vec3::Ones();
  Vec3 scale_sigma = Vec3::Zero();
  Vec3 misalignment_rad = Vec3::Zero();  // K_xy, K_xz, K_yz
  Vec3 misalignment_sigma_rad = Vec3::Zero();
  double gravity_mps2 = 9.80665;
  // quality
  double residual_rms_mps2 = 0.0;
  double residual_max_mps2 = 0.0;
  int poses = 0;
  std::optional<AccelFullMatrix> full_matrix;  // least-squares-12 only
  // calibrated = M·(raw − bias), M = [diag(scale)(I+K)]⁻¹ (README.md,
  // conventions) in chip axes; with full_matrix M = A⁻¹, board frame.
  Vec3 apply(const Vec3& raw_mps2) const;
};

struct MagSection {
  std::string chip_id;  // e.g. "HMC5883L ID=H43"
  std::string method;   // to_string(MagFitMethod) or "thesis-min-max"
  Vec3 hard_iron_uT = Vec3::Zero();
  Vec3 hard_iron_sigma_uT = Vec3::Zero();
  Mat3 soft_iron = Mat3::Identity();
  Mat3 soft_iron_sigma = Mat3::Zero();
  double radius_uT = 0.0;
  // quality
  double residual_rms_uT = 0.0;
  double residual_percent = 0.0;
  double raw_field_uT = 0.0;
  std::optional<double> expected_field_uT;
  double coverage = 0.0;
  double heading_error_deg = 0.0;
  int samples = 0;
  Vec3 apply(const Vec3& raw_uT) const { return soft_iron * (raw_uT - hard_iron_uT); }
};

// Gyroscope bias against die temperature (ITG-3200 TEMP_OUT):
// bias(T) = bias_rad_s + Σ_k c_k (T − T_ref)^k, k = 1..N
// (temperature_coefficients[k−1] = c_k, rad/s per °C^k). The estimator that
// fills it lives in src/estimation; this is its file representation.
// What the rests behind a gyro calibration were (GyroCalibration's quality).
struct GyroQuality {
  int samples = 0;
  double duration_s = 0.0;       // of the samples
  double rest_s = 0.0;           // time at rest used
  double still_fraction = 0.0;   // of the windows
  double temperature_min_c = 0.0, temperature_max_c = 0.0;  // die temperature over the rests
  Vec3 residual_rms_rad_s = Vec3::Zero();  // rest windows' means about the model
};

struct GyroBiasModel {
  std::string chip_id;  // e.g. "ITG-3200 WHO_AM_I=0x68"
  std::string method;   // e.g. "rest-average", "temperature-polynomial"
  double reference_temperature_c = 25.0;
  Vec3 bias_rad_s = Vec3::Zero();
  Vec3 bias_sigma_rad_s = Vec3::Zero();
  std::vector<Vec3> temperature_coefficients;
  std::vector<Vec3> temperature_coefficients_sigma;  // version 2; empty from a version 1 file
  std::optional<GyroQuality> quality;                // version 3; absent from older files
  Vec3 bias_at(double temperature_c) const;
  Vec3 apply(const Vec3& rate_rad_s, double temperature_c) const { return rate_rad_s - bias_at(temperature_c); }
};

struct CalibrationFile {
  int version = kCalibrationFormatVersion;
  std::string created;  // ISO 8601, e.g. "2026-03-01T12:30:00Z"
  std::optional<AccelSection> accel;
  std::optional<MagSection> mag;
  std::optional<GyroBiasModel> gyro;
};

AccelSection to_section(const AccelCalibration& cal, std::string chip_id, std::string method = "least-squares-9");
AccelSection to_section(const AccelReferenceCalibration& cal, std::string chip_id);  // "least-squares-12"
MagSection to_section(const MagCalibration& cal, std::string chip_id);
GyroBiasModel to_section(const GyroCalibration& cal, std::string chip_id);

// The current UTC time as ISO 8601 ("2026-03-01T12:30:00Z").
std::string iso8601_now_utc();
// YYYY-MM-DD, optionally followed by Thh:mm[:ss[.fff]] and Z or ±hh:mm.
bool is_iso8601(const std::string& text);

std::string to_toml(const CalibrationFile& file);
// Errors (Parse, device = source name): "FILE: line N: key 'K': what".
Result<CalibrationFile> parse_calibration(const std::string& toml_text, const std::string& source_name);
Result<CalibrationFile> load_calibration(const std::string& path);
Status save_calibration(const std::string& path, const CalibrationFile& file);

}  // namespace imulab::calib
