// End-to-end: `imulab calibrate … --from` a plain CSV recorded elsewhere, on
// the files in ../shared/data/rawlogs (skipped when absent): columns from the
// header row or by number, the unit by option (counts with a gain, gauss,
// µT, g); the --json model checked against the data itself by applying its
// documented convention, calibrated = soft_iron · (raw − hard_iron).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "calib/csv_import.hpp"
#include "core/vec.hpp"
#include "run_command.hpp"

using imulab::Mat3;
using imulab::Vec3;
using imulab::testing::imulab_binary;
using imulab::testing::run_command;
using nlohmann::json;

namespace {

std::string rawlog(const char* name) { return std::string(IMULAB_SHARED_DATA_DIR) + "/rawlogs/" + name; }
std::string temp(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("imulab_csv_cli_" + std::to_string(getpid()) + "_" + name)).string();
}

std::vector<std::string> calibrate(std::vector<std::string> args) {
  std::vector<std::string> argv{imulab_binary(), "calibrate"};
  argv.insert(argv.end(), args.begin(), args.end());
  return argv;
}

Vec3 vec(const json& j) { return Vec3(j[0].get<double>(), j[1].get<double>(), j[2].get<double>()); }
Mat3 mat(const json& j) {
  Mat3 m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m(r, c) = j[r][c].get<double>();
  return m;
}

// std/mean of |v|: 0 for a sphere.
double spread(const std::vector<Vec3>& v) {
  double s = 0, s2 = 0;
  for (const auto& x : v) {
    s += x.norm();
    s2 += x.squaredNorm();
  }
  const double n = static_cast<double>(v.size()), mean = s / n;
  return std::sqrt(std::max(0.0, s2 / n - mean * mean)) / mean;
}

// The file's raw samples in µT, read independently of the command.
std::vector<Vec3> raw_uT(const std::string& path, double lsb_per_gauss) {
  imulab::calib::CsvImportOptions o;
  o.unit = imulab::calib::CsvUnit::CountsPerGauss;
  o.gain = lsb_per_gauss;
  auto d = imulab::calib::load_xyz_csv(path, o);
  EXPECT_TRUE(d.ok()) << d.error().to_string();
  return d.ok() ? d->xyz : std::vector<Vec3>{};
}

}  // namespace

TEST(CalibrateCsv, FullSphereSweepByHeaderAndByColumnNumbersAndInEveryMagneticUnit) {
  const std::string path = rawlog("sensor-fusion__set-2_full-sphere_hmc5883l_compass.csv");
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "no " << path << " (../shared/data absent)";
  // Header t_s,mag_x_raw,mag_y_raw,mag_z_raw; counts at 1090 LSB/Ga (data README).
  auto r = run_command(calibrate({"mag", "--from", path, "--unit", "counts-per-gauss", "--gain", "1090", "--json"}));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["method"], "ellipsoid-3d");
  EXPECT_EQ(j["quality"]["samples"], 8190);
  const Vec3 hard = vec(j["hard_iron"]), hard_sigma = vec(j["hard_iron_sigma"]);
  const Mat3 soft = mat(j["soft_iron"]);
  EXPECT_GT(hard_sigma.minCoeff(), 0.0);
  EXPECT_EQ(j["soft_iron_sigma"].size(), 3u);
  // The stated spread (tests/calib/test_mag_calibration.cpp: 0.136 → 0.0046):
  // the JSON's own figures, and the same figure recomputed here from the
  // file with the JSON's hard_iron and soft_iron in its documented convention.
  const double calibrated = j["quality"]["calibrated_spread"].get<double>();
  EXPECT_LT(calibrated, 0.008);
  EXPECT_GT(j["quality"]["raw_spread"].get<double>() / calibrated, 15.0);
  std::vector<Vec3> corrected;
  for (const Vec3& m : raw_uT(path, 1090)) corrected.push_back(soft * (m - hard));
  ASSERT_EQ(corrected.size(), 8190u);
  EXPECT_NEAR(spread(corrected), calibrated, 1e-9);
  // The hard iron's sign and size: the raw x, y, z mid-ranges (min/max) agree with it to a few µT.
  Vec3 lo = Vec3::Constant(1e9), hi = Vec3::Constant(-1e9);
  for (const Vec3& m : raw_uT(path, 1090)) {
    lo = lo.cwiseMin(m);
    hi = hi.cwiseMax(m);
  }
  EXPECT_LT(((lo + hi) / 2 - hard).cwiseAbs().maxCoeff(), 3.0) << hard.transpose();

  // The same columns by number (2, 3, 4 of t_s, x, y, z): the same model.
  auto by_number = run_command(
      calibrate({"mag", "--from", path, "--unit", "counts-per-gauss", "--gain", "1090", "--columns", "2,3,4", "--json"}));
  ASSERT_EQ(by_number.exit_code, 0) << by_number.err;
  EXPECT_EQ(json::parse(by_number.out)["hard_iron"], j["hard_iron"]);
  EXPECT_EQ(json::parse(by_number.out)["soft_iron"], j["soft_iron"]);

  // The same data written in gauss and in µT, without a header (three
  // columns): the unit option converts them to the same µT.
  const std::string gauss = temp("sphere_gauss.csv"), micro = temp("sphere_ut.csv");
  {
    std::ofstream g(gauss), u(micro);
    g.precision(17);
    u.precision(17);
    for (const Vec3& m : raw_uT(path, 1090)) {
      g << m.x() / 100 << "," << m.y() / 100 << "," << m.z() / 100 << "\n";
      u << m.x() << "," << m.y() << "," << m.z() << "\n";
    }
  }
  for (const auto& [file, unit] : {std::pair{gauss, "gauss"}, std::pair{micro, "µT"}}) {
    auto c = run_command(calibrate({"mag", "--from", file, "--unit", unit, "--json"}));
    ASSERT_EQ(c.exit_code, 0) << unit << ": " << c.err;
    const json k = json::parse(c.out);
    EXPECT_LT((vec(k["hard_iron"]) - hard).norm(), 1e-5) << unit;  // a wrong factor would be 100x off
    EXPECT_LT((mat(k["soft_iron"]) - soft).norm(), 1e-7) << unit;
  }
  std::filesystem::remove(gauss);
  std::filesystem::remove(micro);
  // An accelerometer unit for the magnetometer is a usage error naming it.
  auto wrong = run_command(calibrate({"mag", "--from", path, "--unit", "g"}));
  EXPECT_EQ(wrong.exit_code, 2);
  EXPECT_NE(wrong.err.find("--unit g is not a unit of the magnetometer"), std::string::npos) << wrong.err;
}

TEST(CalibrateCsv, RazorCloudCalibratesToItsStatedSpread) {
  const std::string path = rawlog("razor-9dof-ahrs__magnetom.csv");
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "no " << path << " (../shared/data absent)";
  auto r = run_command(calibrate({"mag", "--from", path, "--unit", "counts-per-gauss", "--gain", "1090", "--json"}));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  // tests/calib/test_mag_calibration.cpp: 0.172 → 0.056 (a drifting cloud, not an ellipsoid).
  const double calibrated = j["quality"]["calibrated_spread"].get<double>();
  EXPECT_LT(calibrated, 0.07);
  EXPECT_GT(j["quality"]["raw_spread"].get<double>() / calibrated, 2.5);
  std::vector<Vec3> corrected;
  for (const Vec3& m : raw_uT(path, 1090)) corrected.push_back(mat(j["soft_iron"]) * (m - vec(j["hard_iron"])));
  EXPECT_NEAR(spread(corrected), calibrated, 1e-9);
}

TEST(CalibrateCsv, TheUnmovedRecordingIsRefusedWithAReason) {
  const std::string path = rawlog("sensor-fusion__set-2_unmoved-10min_hmc5883l_compass.csv");
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "no " << path << " (../shared/data absent)";
  // Ten minutes without moving: one direction, noise around it. No fit.
  auto r = run_command(calibrate({"mag", "--from", path, "--unit", "counts-per-gauss", "--gain", "1090"}));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("magnetometer calibration: "), std::string::npos) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
}

TEST(CalibrateCsv, SisFallAccelerometerByColumnNumbersWithARate) {
  const std::string path = rawlog("SisFall__D07_SA01_R01.txt");
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "no " << path << " (../shared/data absent)";
  // SisFall__Readme.txt: columns 1-3 the ADXL345, 13 bits over ±16 g (256 LSB/g), 200 Hz, no header,
  // no time column. D07 (sit down slowly, wait, get up) holds too few distinct poses for a fit.
  const std::vector<std::string> base{"accel", "--from", path, "--unit", "counts-per-g", "--gain", "256",
                                      "--columns", "1,2,3"};
  auto no_rate = run_command(calibrate(base));
  EXPECT_EQ(no_rate.exit_code, 2) << no_rate.err;
  EXPECT_NE(no_rate.err.find("needs a time column (--time-column NAME) or the sample rate (--rate HZ)"),
            std::string::npos)
      << no_rate.err;
  std::vector<std::string> with_rate = base;
  with_rate.insert(with_rate.end(), {"--rate", "200"});
  auto r = run_command(calibrate(with_rate));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("distinct static poses"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("need at least 10"), std::string::npos) << r.err;
}

// --format sisfall on a file written here in SisFall's shape (nine integers,
// ", " separated, ';' terminators, CRLF, no header, 200 Hz) with a known
// ADXL345 bias: the fit finds it, the MMA8451Q's columns (no bias) give none,
// and a clipped row (the ADXL345's 13-bit +4095) is left out and counted.
TEST(CalibrateCsv, SisFallFormatOnAFileOfKnownBias) {
  const Vec3 bias_g(0.05, 0.0, -0.03);
  const double golden = 3.14159265358979323846 * (3.0 - std::sqrt(5.0));
  std::string text;
  int k = 0;
  constexpr int kPoses = 14;
  for (int p = 0; p < kPoses; ++p) {
    const double z = 1.0 - 2.0 * (p + 0.5) / kPoses, r = std::sqrt(1.0 - z * z);
    const Vec3 pose(r * std::cos(golden * p), r * std::sin(golden * p), z);
    for (int i = 0; i < 700; ++i, ++k) {  // 0.5 s of a turn (a shake), then 3 s at rest, at 200 Hz
      const bool turning = i < 100;
      const Vec3 g = turning ? Vec3(pose + 0.5 * Vec3(std::sin(0.3 * k), std::cos(0.2 * k), std::sin(0.1 * k))) : pose;
      // A deterministic wiggle of ~2 counts keeps the quantisation from biasing the means.
      const Vec3 w(std::sin(0.9 * k), std::sin(1.7 * k + 1), std::sin(2.3 * k + 2));
      const Vec3 adxl = (g + bias_g) * 256.0 + 2.0 * w, mma = g * 1024.0 + 4.0 * w;
      const bool clip = k == 1800;  // at rest in the third pose
      char line[160];
      std::snprintf(line, sizeof line, "%4.0f,%4.0f,%4.0f,%4d,%4d,%4d,%4.0f,%4.0f,%4.0f;\r\n",
                    clip ? 4095.0 : std::round(adxl.x()), std::round(adxl.y()), std::round(adxl.z()), 0, -3, 1,
                    std::round(mma.x()), std::round(mma.y()), std::round(mma.z()));
      text += line;
    }
  }
  const std::string path = temp("sisfall_known.txt");
  std::ofstream(path, std::ios::binary) << text;
  auto a = run_command(calibrate({"accel", "--from", path, "--format", "sisfall", "--json"}));
  ASSERT_EQ(a.exit_code, 0) << a.err;
  EXPECT_NE(a.err.find("1 saturated row(s) (an axis at the chip's full scale, first on line 1801)"), std::string::npos)
      << a.err;
  const Vec3 bias = vec(json::parse(a.out)["bias"]) / 9.80665;
  EXPECT_LT((bias - bias_g).norm(), 0.002) << bias.transpose();  // 2 mg: half a count
  auto m = run_command(calibrate({"accel", "--from", path, "--format", "sisfall-mma8451q", "--json"}));
  ASSERT_EQ(m.exit_code, 0) << m.err;
  EXPECT_LT((vec(json::parse(m.out)["bias"]) / 9.80665).norm(), 0.002);
  // The format sets the unit: giving one too is a usage error; mag has no SisFall input.
  auto both = run_command(calibrate({"accel", "--from", path, "--format", "sisfall", "--unit", "g"}));
  EXPECT_EQ(both.exit_code, 2);
  EXPECT_NE(both.err.find("--format sisfall sets the columns"), std::string::npos) << both.err;
  auto mag = run_command(calibrate({"mag", "--from", path, "--format", "sisfall"}));
  EXPECT_EQ(mag.exit_code, 2);
  EXPECT_NE(mag.err.find("SisFall has no magnetometer"), std::string::npos) << mag.err;
  std::filesystem::remove(path);
}

TEST(CalibrateCsv, SisFallFormatOnTheRealFile) {
  const std::string path = rawlog("SisFall__D07_SA01_R01.txt");
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "no " << path << " (../shared/data absent)";
  // Read by the format (no --unit/--columns/--rate): every row, and D07's too
  // few distinct poses refused as by the column numbers above.
  auto r = run_command(calibrate({"accel", "--from", path, "--format", "sisfall"}));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("distinct static poses"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(path), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("saturated"), std::string::npos) << r.err;
}
