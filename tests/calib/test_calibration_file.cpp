// Calibration files (TOML): write + read round trip, and one-line errors
// naming file, line and key for an unknown key, a wrong version, a missing
// field, a bad date; version 2's full accelerometer matrix and gyro
// coefficient uncertainties, and version 1 files still loading.
#include <gtest/gtest.h>

#include <filesystem>

#include "calib/calibration_file.hpp"

using namespace imulab;
using namespace imulab::calib;

namespace {

CalibrationFile example() {
  CalibrationFile f;
  f.created = "2026-03-01T12:30:00Z";
  AccelSection a;
  a.chip_id = "ADXL345 DEVID=0xE5";
  a.method = "least-squares-9";
  a.bias_mps2 = Vec3(0.2451, 0.3921, 0.5394);
  a.bias_sigma_mps2 = Vec3(0.0022, 0.0021, 0.0021);
  a.scale = Vec3(1.0348, 1.0101, 0.9948);
  a.scale_sigma = Vec3(3.4e-4, 3.4e-4, 3.3e-4);
  a.misalignment_rad = Vec3(0.0039, -0.0033, 0.0023);
  a.misalignment_sigma_rad = Vec3(2.4e-4, 2.4e-4, 2.4e-4);
  a.gravity_mps2 = 9.79712;
  a.residual_rms_mps2 = 0.0061;
  a.residual_max_mps2 = 0.0150;
  a.poses = 26;
  f.accel = a;
  MagSection m;
  m.chip_id = "HMC5883L ID=H43";
  m.method = "ellipsoid-3d";
  m.hard_iron_uT = Vec3(-11.07, -5.25, 3.02);
  m.hard_iron_sigma_uT = Vec3(0.002, 0.002, 0.002);
  m.soft_iron << 0.962, -0.002, -0.001, -0.002, 1.040, 0.002, -0.001, 0.002, 1.0;
  m.soft_iron_sigma = Mat3::Constant(4e-5);
  m.radius_uT = 44.9;
  m.residual_rms_uT = 0.09;
  m.residual_percent = 0.2;
  m.raw_field_uT = 45.1;
  m.expected_field_uT = 44.9;
  m.coverage = 1.0;
  m.heading_error_deg = 0.21;
  m.samples = 4388;
  f.mag = m;
  GyroBiasModel g;
  g.chip_id = "ITG-3200 WHO_AM_I=0x68";
  g.method = "temperature-polynomial";
  g.reference_temperature_c = 25.0;
  g.bias_rad_s = Vec3(0.0175, -0.0349, 0.0087);
  g.bias_sigma_rad_s = Vec3(1e-4, 1e-4, 1e-4);
  g.temperature_coefficients = {Vec3(-2.6e-3, 7e-4, 5.2e-3), Vec3(1e-5, 0, -2e-5)};
  g.temperature_coefficients_sigma = {Vec3(8e-5, 9e-5, 7e-5), Vec3(2e-6, 2e-6, 3e-6)};
  g.quality = GyroQuality{3000, 299.9, 298.0, 1.0, 22.05, 25.3, Vec3(1.1e-4, 9e-5, 1.3e-4)};
  f.gyro = g;
  return f;
}

// Replaces the first occurrence of `from` in the example's text.
std::string edited(const std::string& from, const std::string& to) {
  std::string text = to_toml(example());
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

int line_of(const std::string& text, const std::string& what) {
  const auto at = text.find(what);
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n'));
}

}  // namespace

TEST(CalibrationFile, RoundTripsEverySectionExactly) {
  const CalibrationFile f = example();
  const std::string text = to_toml(f);
  auto back = parse_calibration(text, "cal.toml");
  ASSERT_TRUE(back.ok()) << back.error().to_string() << "\n" << text;
  EXPECT_EQ(back->version, 3);
  EXPECT_EQ(back->created, f.created);
  ASSERT_TRUE(back->accel && back->mag && back->gyro);
  EXPECT_EQ(back->accel->chip_id, f.accel->chip_id);
  EXPECT_EQ(back->accel->bias_mps2, f.accel->bias_mps2);  // shortest exact decimal: bit-identical
  EXPECT_EQ(back->accel->misalignment_sigma_rad, f.accel->misalignment_sigma_rad);
  EXPECT_EQ(back->accel->poses, 26);
  EXPECT_EQ(back->mag->soft_iron, f.mag->soft_iron);
  EXPECT_EQ(back->mag->hard_iron_uT, f.mag->hard_iron_uT);
  EXPECT_EQ(back->mag->expected_field_uT, f.mag->expected_field_uT);
  EXPECT_EQ(back->mag->method, "ellipsoid-3d");
  EXPECT_EQ(back->gyro->temperature_coefficients.size(), 2u);
  EXPECT_EQ(back->gyro->temperature_coefficients[1], f.gyro->temperature_coefficients[1]);
  EXPECT_EQ(back->gyro->temperature_coefficients_sigma[1], f.gyro->temperature_coefficients_sigma[1]);
  ASSERT_TRUE(back->gyro->quality.has_value());
  EXPECT_EQ(back->gyro->quality->samples, 3000);
  EXPECT_EQ(back->gyro->quality->temperature_max_c, 25.3);
  EXPECT_EQ(back->gyro->quality->residual_rms_rad_s, f.gyro->quality->residual_rms_rad_s);
  EXPECT_FALSE(back->accel->full_matrix.has_value());
  EXPECT_EQ(to_toml(*back), text);

  // Through a file too, and with only one section.
  const std::string path = (std::filesystem::temp_directory_path() / "imulab_test_cal.toml").string();
  CalibrationFile only_mag;
  only_mag.created = iso8601_now_utc();
  only_mag.mag = f.mag;
  ASSERT_TRUE(save_calibration(path, only_mag).ok());
  auto loaded = load_calibration(path);
  ASSERT_TRUE(loaded.ok()) << loaded.error().to_string();
  EXPECT_FALSE(loaded->accel.has_value());
  EXPECT_TRUE(loaded->mag.has_value());
  std::filesystem::remove(path);
}

TEST(CalibrationFile, GyroBiasPolynomialInTemperature) {
  const GyroBiasModel g = example().gyro.value();
  EXPECT_EQ(g.bias_at(25.0), g.bias_rad_s);
  const double dt = 30.0 - 25.0;
  const Vec3 expected = g.bias_rad_s + g.temperature_coefficients[0] * dt + g.temperature_coefficients[1] * dt * dt;
  EXPECT_LT((g.bias_at(30.0) - expected).norm(), 1e-15);
}

TEST(CalibrationFile, ErrorsNameFileLineAndKey) {
  {
    const std::string text = edited("poses = 26", "poses = 26\nposes_used = 3");
    auto r = parse_calibration(text, "a.toml");
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().device, "a.toml");
    EXPECT_EQ(r.error().message,
              "line " + std::to_string(line_of(text, "poses_used")) + ": unknown key 'accel.quality.poses_used'");
  }
  {
    const std::string text = edited("version = 3", "version = 4");
    auto r = parse_calibration(text, "b.toml");
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().to_string(), "b.toml: parse error: line 3: key 'version' is 4, this program reads versions 1 to 3");
  }
  {
    const std::string text = edited("hard_iron_uT = [-11.07, -5.25, 3.02]\n", "");
    auto r = parse_calibration(text, "c.toml");
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().message, "line " + std::to_string(line_of(text, "[mag]")) + ": key 'mag.hard_iron_uT' is missing");
  }
  {
    auto r = parse_calibration(edited("2026-03-01T12:30:00Z", "1 March 2026"), "d.toml");
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("line 4: key 'created'"), std::string::npos) << r.error().message;
  }
  {
    auto r = parse_calibration(edited("scale = [", "scale = [\"x\", "), "e.toml");
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("key 'accel.scale'"), std::string::npos) << r.error().message;
  }
  {
    auto r = parse_calibration("format = \"imulab-calibration\"\nversion = 1\ncreated = [", "f.toml");
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("line 3"), std::string::npos) << r.error().message;
  }
  EXPECT_FALSE(load_calibration("/nonexistent/cal.toml").ok());
}

TEST(CalibrationFile, Iso8601) {
  EXPECT_TRUE(is_iso8601("2026-03-01"));
  EXPECT_TRUE(is_iso8601("2026-03-01T12:30:00Z"));
  EXPECT_TRUE(is_iso8601("2026-03-01T12:30:00.25+01:00"));
  EXPECT_FALSE(is_iso8601("2026-13-01"));
  EXPECT_FALSE(is_iso8601("01/03/2026"));
  EXPECT_TRUE(is_iso8601(iso8601_now_utc()));
}

TEST(CalibrationFile, FullMatrixRoundTripsAndIsWhatApplyUses) {
  CalibrationFile f = example();
  AccelFullMatrix m;
  m.mounting_rotation_rad = Vec3(0.01, -0.02, 0.015);
  m.sensitivity = Mat3(f.accel->scale.asDiagonal()) * cross_axis_matrix(f.accel->misalignment_rad) *
                  mounting_matrix(m.mounting_rotation_rad);
  m.sensitivity_sigma = Mat3::Constant(3e-4);
  m.mounting_rotation_sigma_rad = Vec3::Constant(2e-4);
  f.accel->method = "least-squares-12";
  f.accel->full_matrix = m;
  const std::string text = to_toml(f);
  auto back = parse_calibration(text, "full.toml");
  ASSERT_TRUE(back.ok()) << back.error().to_string() << "\n" << text;
  ASSERT_TRUE(back->accel->full_matrix.has_value());
  EXPECT_EQ(back->accel->full_matrix->sensitivity, m.sensitivity);
  EXPECT_EQ(back->accel->full_matrix->mounting_rotation_rad, m.mounting_rotation_rad);
  EXPECT_EQ(back->accel->full_matrix->mounting_rotation_sigma_rad, m.mounting_rotation_sigma_rad);
  // apply = A⁻¹ (raw − bias): a reading made through A comes back as the board-frame force.
  const Vec3 f_board(1.0, -2.0, 9.5);
  const Vec3 raw = m.sensitivity * f_board + f.accel->bias_mps2;
  EXPECT_LT((back->accel->apply(raw) - f_board).norm(), 1e-12);
  // Without the matrix the same section undoes scale and cross-axis only: the rotation stays.
  AccelSection nine = *back->accel;
  nine.full_matrix.reset();
  EXPECT_NEAR((nine.apply(raw) - mounting_matrix(m.mounting_rotation_rad) * f_board).norm(), 0.0, 1e-12);
}

TEST(CalibrationFile, Version1FilesStillLoadAndCannotHoldVersion2Keys) {
  // Version 1 as it was written: no temperature_coefficients_sigma, no matrix.
  std::string v1 = to_toml(example());
  v1.replace(v1.find("version = 3"), 11, "version = 1");
  v1.erase(v1.find("\n[gyro.quality]"));  // the last table
  const auto sigma_line = v1.find("temperature_coefficients_sigma");
  v1.erase(sigma_line, v1.find('\n', sigma_line) + 1 - sigma_line);
  auto r = parse_calibration(v1, "v1.toml");
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_EQ(r->version, 1);
  EXPECT_TRUE(r->gyro->temperature_coefficients_sigma.empty());
  EXPECT_EQ(r->gyro->temperature_coefficients.size(), 2u);
  // Rewritten, it becomes a current (version 3) file that reads back, the
  // unknown sigmas still unknown (found by fuzz_calibration: the empty list
  // written was refused by the reader), and no quality table.
  const std::string v2 = to_toml(*r);
  EXPECT_NE(v2.find("version = 3"), std::string::npos);
  EXPECT_EQ(v2.find("[gyro.quality]"), std::string::npos) << v2;
  EXPECT_EQ(v2.find("temperature_coefficients_sigma"), std::string::npos) << v2;
  auto again = parse_calibration(v2, "v2.toml");
  ASSERT_TRUE(again.ok()) << again.error().to_string();
  EXPECT_TRUE(again->gyro->temperature_coefficients_sigma.empty());
  EXPECT_EQ(again->gyro->temperature_coefficients, r->gyro->temperature_coefficients);
  EXPECT_FALSE(again->gyro->quality.has_value());

  // Version 2: the sigmas, no quality table (an unknown key there).
  std::string v2_file = to_toml(example());
  v2_file.replace(v2_file.find("version = 3"), 11, "version = 2");
  auto v2_quality = parse_calibration(v2_file, "v2q.toml");
  ASSERT_FALSE(v2_quality.ok());
  EXPECT_NE(v2_quality.error().message.find("unknown key 'gyro.quality'"), std::string::npos)
      << v2_quality.error().message;
  v2_file.erase(v2_file.find("\n[gyro.quality]"));
  auto v2_read = parse_calibration(v2_file, "v2.toml");
  ASSERT_TRUE(v2_read.ok()) << v2_read.error().to_string();
  EXPECT_EQ(v2_read->gyro->temperature_coefficients_sigma.size(), 2u);
  EXPECT_FALSE(v2_read->gyro->quality.has_value());
  // Version 3 with a quality table missing a key: named.
  auto no_rest = parse_calibration(edited("rest_s = 298.0\n", ""), "q.toml");
  ASSERT_FALSE(no_rest.ok());
  EXPECT_NE(no_rest.error().message.find("key 'gyro.quality.rest_s' is missing"), std::string::npos)
      << no_rest.error().message;

  std::string v1_matrix = v1;
  v1_matrix.replace(v1_matrix.find("gravity_mps2"), 0, "sensitivity = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]\n");
  auto bad = parse_calibration(v1_matrix, "v1m.toml");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("unknown key 'accel.sensitivity'"), std::string::npos) << bad.error().message;

  auto short_sigma = parse_calibration(edited("temperature_coefficients_sigma = [[8e-05, 9e-05, 7e-05], ",
                                              "temperature_coefficients_sigma = ["),
                                       "s.toml");
  ASSERT_FALSE(short_sigma.ok());
  EXPECT_NE(short_sigma.error().message.find(
                "key 'gyro.temperature_coefficients_sigma' has 1 entries, 'gyro.temperature_coefficients' 2"),
            std::string::npos)
      << short_sigma.error().message;
}
