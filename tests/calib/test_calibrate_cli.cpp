// End-to-end: `imulab calibrate` on the emulated stick — gyro on the rig
// (warm-up, temperature model, a shaken board refused), the 12-parameter
// accelerometer fit with a chip mounted askew, every sensor from a
// recording into one file, and the guided procedures with an emulated
// operator answering prompts fed on stdin (a pose shaken and asked again,
// the magnetometer's live coverage, Ctrl-C and end of input: nothing written).
// Known truth: the emulator's error models (src/sim/physics.cpp) and the
// settings in the scenario file given with --sim-config.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "calib/calibration_file.hpp"
#include "core/units.hpp"
#include "rig_recording.hpp"
#include "run_command.hpp"

using imulab::Vec3;
using imulab::testing::imulab_binary;
using imulab::testing::run_command;
using imulab::testing::StdinInput;
using nlohmann::json;

namespace {

std::string temp(const std::string& name) { return imulab::testing::temp_path("cli_" + name); }

// A scenario with a known turn-on bias and an askew accelerometer.
std::string scenario_file() {
  const std::string path = temp("scenario.toml");
  std::ofstream(path) << "seed = 5\n[errors]\ngyro_bias_dps = [1.0, -2.0, 0.5]\naccel_mounting_deg = [0.8, -0.5, 1.2]\n";
  return path;
}

std::vector<std::string> calibrate(std::vector<std::string> args) {
  std::vector<std::string> argv{imulab_binary(), "calibrate"};
  argv.insert(argv.end(), args.begin(), args.end());
  return argv;
}

Vec3 vec(const json& j) { return Vec3(j[0].get<double>(), j[1].get<double>(), j[2].get<double>()); }

// The default gyro temperature coefficients (rad/s per °C) and the scenario's bias.
Vec3 gyro_truth_rad_s(double temperature_c) {
  const Vec3 bias_dps(1.0, -2.0, 0.5), slope_dps(-0.15, 0.04, 0.3);
  return (bias_dps + slope_dps * (temperature_c - 25.0)) * imulab::units::kRadPerDeg;
}

}  // namespace

TEST(CalibrateGyro, OnTheRigRecoversTurnOnBiasAndTemperatureModelAndWritesTheFile) {
  const std::string cal = temp("gyro.toml");
  std::filesystem::remove(cal);
  auto r = run_command(calibrate({"gyro", "--bus", "sim", "--sim-config", scenario_file(), "--json", "--out", cal}));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["method"], "temperature-polynomial");
  const Vec3 bias = vec(j["bias"]), sigma = vec(j["bias_sigma"]);
  const Vec3 slope = vec(j["temperature_coefficients"][0]), slope_sigma = vec(j["temperature_coefficients_sigma"][0]);
  const Vec3 truth = gyro_truth_rad_s(j["reference_temperature_c"].get<double>());
  const Vec3 slope_truth = Vec3(-0.15, 0.04, 0.3) * imulab::units::kRadPerDeg;
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT(std::abs(bias[i] - truth[i]), 3 * sigma[i]) << i;
    EXPECT_LT(std::abs(slope[i] - slope_truth[i]), 3 * slope_sigma[i]) << i;
  }
  auto file = imulab::calib::load_calibration(cal);
  ASSERT_TRUE(file.ok()) << file.error().to_string();
  ASSERT_TRUE(file->gyro.has_value());
  EXPECT_EQ(file->gyro->chip_id, "ITG-3200 WHO_AM_I=0x68");
  EXPECT_EQ(file->gyro->temperature_coefficients_sigma.size(), 1u);
  // The quality figures travel with the model (format version 3), as the JSON gives them.
  ASSERT_TRUE(file->gyro->quality.has_value());
  EXPECT_EQ(file->gyro->quality->samples, j["quality"]["samples"].get<int>());
  EXPECT_EQ(file->gyro->quality->rest_s, j["quality"]["rest_s"].get<double>());
  EXPECT_EQ(file->gyro->quality->temperature_max_c, j["quality"]["temperature_max_c"].get<double>());
  EXPECT_GT(file->gyro->quality->temperature_max_c - file->gyro->quality->temperature_min_c, 1.0);  // the warm-up
  EXPECT_EQ(file->gyro->quality->residual_rms_rad_s, vec(j["quality"]["residual_rms"]));
  EXPECT_LT((file->gyro->bias_at(28.0) - gyro_truth_rad_s(28.0)).cwiseAbs().maxCoeff(), 0.03 * imulab::units::kRadPerDeg);
}

TEST(CalibrateGyro, AShakenBoardIsRefusedAndNothingIsWritten) {
  const std::string cal = temp("shaken.toml");
  std::filesystem::remove(cal);
  auto r = run_command(calibrate({"gyro", "--bus", "sim", "--sim-shake", "1", "--out", cal}));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("gyroscope calibration: the board moved"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("(first 10.0 s in;"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(cal));
}

TEST(CalibrateAccel, ReferenceMethodSeesTheMountingRotationAndTheFileCarriesTheMatrix) {
  const std::string cal = temp("accel12.toml");
  auto r = run_command(calibrate(
      {"accel", "--bus", "sim", "--sim-config", scenario_file(), "--method", "reference", "--json", "--out", cal}));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["method"], "least-squares-12");
  const Vec3 rotation = vec(j["mounting_rotation_rad"]), sigma = vec(j["mounting_rotation_sigma_rad"]);
  const Vec3 truth = Vec3(0.8, -0.5, 1.2) * imulab::units::kRadPerDeg;
  for (int i = 0; i < 3; ++i) EXPECT_LT(std::abs(rotation[i] - truth[i]), 3 * sigma[i]) << i;
  EXPECT_EQ(j["quality"]["poses"], 26);
  EXPECT_LT(j["quality"]["residual_rms_mps2"].get<double>(), 0.015);
  auto file = imulab::calib::load_calibration(cal);
  ASSERT_TRUE(file.ok()) << file.error().to_string();
  ASSERT_TRUE(file->accel && file->accel->full_matrix);
  EXPECT_EQ(file->accel->method, "least-squares-12");
  // apply: the matrix's own reading of a board-frame force comes back.
  const Vec3 f(0.0, 0.0, 9.8);
  const Vec3 raw = file->accel->full_matrix->sensitivity * f + file->accel->bias_mps2;
  EXPECT_LT((file->accel->apply(raw) - f).norm(), 1e-9);
  std::filesystem::remove(cal);
}

namespace {

// Mean of the accelerometer over `count` reads at 100 Hz with the board held at `attitude` (R,P,H).
Vec3 mean_accel(const std::string& attitude, const std::string& offsets, int count = 200) {
  auto r = run_command({imulab_binary(), "read", "--bus", "sim", "--attitude", attitude, "--accel-offsets", offsets,
                        "--period", "0.01", "--count", std::to_string(count), "--json"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  Vec3 sum = Vec3::Zero();
  int n = 0;
  for (const auto& line : imulab::testing::split_lines(r.out)) {
    sum += vec(json::parse(line)["accel"]["mps2"]);
    ++n;
  }
  return n ? Vec3(sum / n) : Vec3::Constant(NAN);
}

}  // namespace

TEST(CalibrateAccel, TheFitsOffsetRegistersRemoveItsBiasInTheChip) {
  // The 9-parameter fit on the rig gives the OFSX..OFSZ values (15.6 mg/LSB,
  // two's complement) for its bias. Written with --accel-offsets, the chip's
  // own bias is then measured the thesis's way, each axis up and down:
  // (up + down)/2 = bias + registers (scale and cross-axis cancel), which
  // must be what the JSON says is left (the registers' quantisation).
  auto r = run_command(calibrate({"accel", "--bus", "sim", "--json"}));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  const json& ofs = j["adxl345_offsets"];
  const Vec3 bias = vec(j["bias"]), remaining = vec(ofs["remaining_bias_mps2"]);
  constexpr double kLsb_mps2 = 15.6e-3 * 9.80665;
  std::string option;
  for (int i = 0; i < 3; ++i) {
    const int reg = ofs["registers"][i].get<int>();
    EXPECT_EQ(reg, static_cast<int>(std::lround(-bias[i] / kLsb_mps2))) << i;
    EXPECT_NEAR(remaining[i], bias[i] + reg * kLsb_mps2, 1e-9) << i;
    EXPECT_LE(std::abs(remaining[i]), kLsb_mps2 / 2 + 1e-12) << i;
    EXPECT_FALSE(ofs["saturated"][i].get<bool>()) << i;
    // Two's complement byte, as the thesis printed its own (0b11111101 = -3).
    const auto byte = static_cast<uint8_t>(static_cast<int8_t>(reg));
    std::string bits = "0b";
    for (int k = 7; k >= 0; --k) bits += (byte >> k) & 1 ? '1' : '0';
    EXPECT_EQ(ofs["register_bytes"][i], bits) << i;
    option += (i ? "," : "") + std::to_string(reg);
  }
  EXPECT_EQ(ofs["option"], "--accel-offsets " + option);
  // Each axis up, then down: x by pitch ±90, y by roll ±90, z level and upside down.
  const std::pair<std::string, std::string> poses[3] = {{"0,90,0", "0,-90,0"}, {"90,0,0", "-90,0,0"}, {"0,0,0", "180,0,0"}};
  constexpr double kMilliG = 9.80665e-3;
  for (int i = 0; i < 3; ++i) {
    SCOPED_TRACE("axis " + std::to_string(i));
    const double with_registers = (mean_accel(poses[i].first, option)[i] + mean_accel(poses[i].second, option)[i]) / 2;
    const double without = (mean_accel(poses[i].first, "0,0,0")[i] + mean_accel(poses[i].second, "0,0,0")[i]) / 2;
    // Without: the emulator's bias (25, 40, 55 mg, thesis Table 3 read as up/down).
    EXPECT_GT(std::abs(without), 20 * kMilliG);
    // With: what the JSON predicts, within the fit's error, the die's warming over the 200 s of
    // the calibration (0.4 mg/°C) and the noise of 400 readings (3 mg).
    EXPECT_NEAR(with_registers, remaining[i], 3 * kMilliG) << "without " << without;
    EXPECT_LT(std::abs(with_registers), 0.5 * 15.6 * kMilliG + 3 * kMilliG);
  }
}

TEST(CalibrateFromRecording, AllThreeSensorsIntoOneFile) {
  const std::string rec = temp("all.imrec"), cal = temp("all.toml");
  imulab::testing::RigRecording recording;
  imulab::testing::record_rig(recording, imulab::testing::rig_motion(60.0, 12, true), rec, 3);
  auto r = run_command(calibrate({"all", "--from", rec, "--json", "--out", cal}));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["accel"]["method"], "least-squares-9");
  EXPECT_EQ(j["mag"]["method"], "ellipsoid-3d");
  EXPECT_EQ(j["gyro"]["method"], "temperature-polynomial");
  // The emulated recording's scenario gives the site: the field check is against the WMM.
  EXPECT_NEAR(j["mag"]["quality"]["field_uT"].get<double>(), j["mag"]["quality"]["expected_field_uT"].get<double>(),
              1.0);
  auto file = imulab::calib::load_calibration(cal);
  ASSERT_TRUE(file.ok()) << file.error().to_string();
  ASSERT_TRUE(file->accel && file->mag && file->gyro);
  EXPECT_EQ(file->accel->chip_id, "ADXL345 DEVID=0xE5");
  EXPECT_EQ(file->mag->chip_id, "HMC5883L ID=H43");
  EXPECT_EQ(file->gyro->chip_id, "ITG-3200 WHO_AM_I=0x68");
  std::filesystem::remove(rec);
  std::filesystem::remove(cal);
}

TEST(CalibrateFromRecording, TooFewPosesIsRefusedClearly) {
  const std::string rec = temp("few.imrec");
  imulab::testing::RigRecording recording;
  imulab::testing::record_rig(recording, imulab::testing::rig_motion(2.0, 5, false), rec, 4);
  auto r = run_command(calibrate({"accel", "--from", rec}));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("found 5 distinct static poses (5 at rest), need at least 10"), std::string::npos) << r.err;
  std::filesystem::remove(rec);
}

TEST(CalibrateGuided, AShakenPoseIsAskedAgainAndTheFitUsesEveryPose) {
  // 14 poses and one repeat: 15 Enters. The operator shakes pose 3 the first time.
  auto r = run_command(calibrate({"accel", "--bus", "sim", "--guided", "--sim-shake", "3", "--json"}), {}, 0,
                       StdinInput{std::string(15, '\n')});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("pose 1/14 (X+): front edge up (x up); hold it still, then press Enter"), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("pose 3: not still within 10 s"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("pose 3: ok"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("pose 14: ok"), std::string::npos) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["quality"]["poses"], 14);
  const double scale[] = {1.035, 1.010, 0.995};  // the emulator's ADXL345 (thesis Table 3 read as up/down)
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(j["scale"][i].get<double>(), scale[i], 0.002) << i;
}

TEST(CalibrateGuided, MagShowsCoverageAndStopsWhenEveryDirectionIsCovered) {
  auto r = run_command(calibrate({"mag", "--bus", "sim", "--guided", "--json"}), {}, 0, StdinInput{"\n"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("coverage 20 of 20 directions"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("every direction covered"), std::string::npos) << r.err;
  EXPECT_EQ(json::parse(r.out)["method"], "ellipsoid-3d");
}

TEST(CalibrateGuided, GyroMovedOnTheFirstHoldIsAskedAgain) {
  auto r = run_command(calibrate({"gyro", "--bus", "sim", "--guided", "--sim-shake", "1", "--json"}), {}, 0,
                       StdinInput{"\n\n"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("the board moved"), std::string::npos) << r.err;
  EXPECT_EQ(json::parse(r.out)["sensor"], "gyro");
}

TEST(CalibrateGuided, CtrlCStopsSayingWhatWasCollectedAndWritesNothing) {
  const std::string cal = temp("stopped.toml");
  std::filesystem::remove(cal);
  // Two poses answered, then the operator waits at the third prompt (stdin open) and presses Ctrl-C.
  auto r = run_command(calibrate({"accel", "--bus", "sim", "--guided", "--out", cal}), {}, 2000,
                       StdinInput{"\n\n", true});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  // In virtual time the two poses take milliseconds of the 2 s.
  EXPECT_NE(r.err.find("pose 3/14"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("stopped by Ctrl-C after 2 of 14 poses: nothing written"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(cal));
  EXPECT_TRUE(r.out.empty()) << r.out;
}

TEST(CalibrateGuided, EndOfInputStopsLikeCtrlC) {
  auto r = run_command(calibrate({"accel", "--bus", "sim", "--guided"}), {}, 0, StdinInput{"\n\n\n"});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("stopped by end of input after 3 of 14 poses: nothing written"), std::string::npos) << r.err;
}

TEST(Calibrate, BadCombinationsAreUsageErrors) {
  auto all = run_command(calibrate({"all", "--bus", "sim"}));
  EXPECT_EQ(all.exit_code, 2);
  EXPECT_NE(all.err.find("calibrate all needs --from a recording"), std::string::npos) << all.err;
  const std::string csv = temp("xyz.csv");
  std::ofstream(csv) << "t,x,y,z\n0,0,0,9.8\n";
  auto ref = run_command(calibrate({"accel", "--from", csv, "--method", "reference", "--unit", "mps2"}));
  EXPECT_EQ(ref.exit_code, 2);
  EXPECT_NE(ref.err.find("--method reference needs the poses' attitudes"), std::string::npos) << ref.err;
  auto gyro_csv = run_command(calibrate({"gyro", "--from", csv}));
  EXPECT_EQ(gyro_csv.exit_code, 2);
  EXPECT_NE(gyro_csv.err.find("a CSV has no die temperature"), std::string::npos) << gyro_csv.err;
  std::filesystem::remove(csv);
  auto help = run_command(calibrate({"--help"}));
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.out.find("--guided"), std::string::npos);
  EXPECT_NE(help.out.find("nothing is written"), std::string::npos);
}
