// End-to-end: the imulab binary on the emulated stick.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include "core/vec.hpp"
#include "run_command.hpp"

using imulab::testing::imulab_binary;
using imulab::testing::run_command;
using imulab::testing::split_lines;
using nlohmann::json;
using imulab::Quat;
using imulab::Vec3;

namespace {

json probe_json(std::vector<std::string> extra, int expected_exit) {
  std::vector<std::string> argv{imulab_binary(), "probe", "--bus", "sim", "--json"};
  argv.insert(argv.end(), extra.begin(), extra.end());
  auto r = run_command(argv);
  EXPECT_EQ(r.exit_code, expected_exit) << r.err;
  return json::parse(r.out);
}

const json& chip(const json& report, const std::string& role) {
  for (const auto& c : report["chips"])
    if (c["role"] == role) return c;
  throw std::runtime_error("no " + role);
}

}  // namespace

TEST(Probe, FindsTheThreeGenuineChipsOnTheDefaultStick) {
  json r = probe_json({}, 0);
  EXPECT_TRUE(r["usable"].get<bool>());
  EXPECT_EQ(chip(r, "accelerometer")["address"], "0x53");
  EXPECT_EQ(chip(r, "accelerometer")["id_registers"][0]["bytes"][0], "0xE5");
  EXPECT_EQ(chip(r, "magnetometer")["part"], "HMC5883L");
  EXPECT_EQ(chip(r, "magnetometer")["id_registers"][0]["bytes"], json({"0x48", "0x34", "0x33"}));
  EXPECT_EQ(chip(r, "gyroscope")["address"], "0x68");
  EXPECT_EQ(chip(r, "gyroscope")["verdict"], "ok");
  EXPECT_TRUE(r["other_addresses"].empty());
}

TEST(Probe, NamesTheQmc5883lCloneAtItsOwnAddress) {
  json r = probe_json({"--mag", "qmc5883l"}, 0);
  const json& m = chip(r, "magnetometer");
  EXPECT_EQ(m["part"], "QMC5883L");
  EXPECT_EQ(m["address"], "0x0D");
  EXPECT_EQ(m["verdict"], "clone");
}

TEST(Probe, ReportsAMissingGyroAndExitsNonZero) {
  json r = probe_json({"--no-gyro"}, 1);
  EXPECT_FALSE(r["usable"].get<bool>());
  const json& g = chip(r, "gyroscope");
  EXPECT_EQ(g["verdict"], "missing");
  EXPECT_TRUE(g["address"].is_null());
  EXPECT_NE(g["detail"].get<std::string>().find("0x68 or 0x69"), std::string::npos);
}

TEST(Probe, AlternativeAddressesAreFound) {
  json r = probe_json({"--accel-address", "0x1D", "--gyro-address", "0x69"}, 0);
  EXPECT_EQ(chip(r, "accelerometer")["address"], "0x1D");
  EXPECT_EQ(chip(r, "gyroscope")["address"], "0x69");
}

TEST(Probe, SaysOnStderrWhichBusItUses) {
  auto r = run_command({imulab_binary(), "probe", "--bus", "sim"});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.err.find("bus: the emulated sensor stick"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("HMC5883L"), std::string::npos);
}

TEST(Read, JsonLinesCarrySiValuesThatMatchTheEmulatedAttitude) {
  // Level board on ideal sensors: specific force (0, 0, g_local), |B| = WMM total at Teruel
  // (45.26 µT in 2026.0), rate 0, die at 25 °C. The ADXL345 offset registers hold the thesis's
  // -3, -3, -5 LSB of 15.6 mg (SPEC §1), so the chip reports x, y -46.8 mg and z -78 mg off:
  // round(256 * (0 - 0.0468)) = -12 and round(256 * (9.7988 / 9.80665 - 0.078)) = 236 counts.
  const double mps2_per_lsb = 9.80665 / 256;
  auto r = run_command({imulab_binary(), "read", "--bus", "sim", "--ideal", "--count", "5", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto lines = split_lines(r.out);
  ASSERT_EQ(lines.size(), 5u);
  for (size_t i = 0; i < lines.size(); ++i) {
    json j = json::parse(lines[i]);
    EXPECT_EQ(j["index"].get<size_t>(), i);
    EXPECT_NEAR(j["t_s"].get<double>(), 0.1 * static_cast<double>(i), 1e-9);  // the 0.1 s period, virtual time
    const auto a = j["accel"]["mps2"];
    EXPECT_DOUBLE_EQ(a[0].get<double>(), -12 * mps2_per_lsb);
    EXPECT_DOUBLE_EQ(a[1].get<double>(), -12 * mps2_per_lsb);
    EXPECT_DOUBLE_EQ(a[2].get<double>(), 236 * mps2_per_lsb);
    const auto m = j["mag"]["uT"];
    const double field = std::hypot(m[0].get<double>(), m[1].get<double>(), m[2].get<double>());
    EXPECT_NEAR(field, 45.26, 0.2);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(j["gyro"]["dps"][i].get<double>(), 0.0, 0.07);  // 1 LSB
    EXPECT_NEAR(j["gyro"]["temperature_c"].get<double>(), 25.0, 0.01);
  }
}

TEST(Read, TableHasUnitsAndOneLinePerSample) {
  auto r = run_command({imulab_binary(), "read", "--bus", "sim", "--count", "3"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("m/s²"), std::string::npos);
  EXPECT_NE(r.out.find("µT"), std::string::npos);
  EXPECT_NE(r.out.find("°/s"), std::string::npos);
  EXPECT_EQ(split_lines(r.out).size(), 2u + 3u);
}

TEST(Read, SameSeedSameNumbers) {
  auto a = run_command({imulab_binary(), "read", "--bus", "sim", "--seed", "5", "--count", "4", "--json"});
  auto b = run_command({imulab_binary(), "read", "--bus", "sim", "--seed", "5", "--count", "4", "--json"});
  auto c = run_command({imulab_binary(), "read", "--bus", "sim", "--seed", "6", "--count", "4", "--json"});
  EXPECT_EQ(a.out, b.out);
  EXPECT_NE(a.out, c.out);
}

TEST(Read, ReadsAllChipsThroughTheCloneToo) {
  auto r = run_command({imulab_binary(), "read", "--bus", "sim", "--mag", "qmc5883l", "--ideal", "--count", "2",
                        "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  json j = json::parse(split_lines(r.out).back());
  const auto m = j["mag"]["uT"];
  EXPECT_NEAR(std::hypot(m[0].get<double>(), m[1].get<double>(), m[2].get<double>()), 45.26, 0.3);
}

TEST(Cli, BadInputIsOneLineAndExitStatusTwo) {
  struct Case {
    std::vector<std::string> args;
    std::string expect;
  } cases[] = {
      {{"read", "--bus", "sim", "--attitude", "1,2"}, "--attitude '1,2' must be ROLL,PITCH,HEADING"},
      {{"read", "--bus", "tcp:1"}, "--bus 'tcp:1' must be /dev/i2c-N or sim"},
      {{"probe", "--mag", "hmc5843"}, "--mag"},
      {{"read", "--count", "0"}, "--count"},
      {{"read", "--bus", "sim", "--accel-offsets", "1,2,300"}, "--accel-offsets '1,2,300' must be X,Y,Z"},
  };
  for (const auto& c : cases) {
    std::vector<std::string> argv{imulab_binary()};
    argv.insert(argv.end(), c.args.begin(), c.args.end());
    auto r = run_command(argv);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << r.err;
  }
}

TEST(Cli, MissingAdapterIsADeviceErrorNamingIt) {
  auto r = run_command({imulab_binary(), "probe", "--bus", "/dev/i2c-97"});
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.err.find("/dev/i2c-97"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("No such file"), std::string::npos) << r.err;
}

TEST(SelfTest, BothChipsPassOnTheEmulatedStickWithTheirDatasheetLimits) {
  auto r = run_command({imulab_binary(), "selftest", "--bus", "sim", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  json j = json::parse(r.out);
  EXPECT_TRUE(j["passed"].get<bool>());
  ASSERT_EQ(j["chips"].size(), 2u);
  const json& accel = j["chips"][0];
  EXPECT_EQ(accel["part"], "ADXL345");
  // Self-test at ±16 g full resolution: X and Z move up, Y moves down (data sheet Table 15).
  EXPECT_GT(accel["axes"][0]["change_lsb"].get<double>(), 0);
  EXPECT_LT(accel["axes"][1]["change_lsb"].get<double>(), 0);
  EXPECT_GT(accel["axes"][2]["change_lsb"].get<double>(), 0);
  const json& mag = j["chips"][1];
  EXPECT_EQ(mag["part"], "HMC5883L");
  EXPECT_EQ(mag["low_limit_counts"], 243);  // data sheet p. 19 at gain 5 (390 LSB/Ga)
  EXPECT_EQ(mag["high_limit_counts"], 575);
  for (const auto& a : mag["axes"]) EXPECT_TRUE(a["passed"].get<bool>());
}

TEST(SelfTest, TheCloneHasNoSelfTestAndIsSaidSo) {
  auto r = run_command({imulab_binary(), "selftest", "--bus", "sim", "--mag", "qmc5883l"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("QMC5883L has no self-test"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("ADXL345: PASS"), std::string::npos) << r.out;
}

TEST(Read, CtrlCEndsCleanlyWithEveryPrintedLineWholeAndASummary) {
  // A billion samples in virtual time would run for hours: SIGINT must end the loop,
  // leave only whole JSON lines behind, and print the counters.
  auto r = run_command({imulab_binary(), "read", "--bus", "sim", "--count", "1000000000", "--json"}, {}, 700);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("stopped by signal after"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("ADXL345:"), std::string::npos) << r.err;
  auto lines = split_lines(r.out);
  ASSERT_GT(lines.size(), 10u);
  for (size_t i = 0; i < lines.size(); ++i) EXPECT_EQ(json::parse(lines[i])["index"].get<size_t>(), i);
  EXPECT_EQ(r.out.back(), '\n');
}

TEST(Read, TraceRecordsEveryTransferWithItsBytes) {
  const std::string trace = ::testing::TempDir() + "/imulab_read_trace.txt";
  std::remove(trace.c_str());
  auto r = run_command({imulab_binary(), "read", "--bus", "sim", "--count", "2", "--trace", trace});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream in(trace);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("0x53 W 00 | 0x53 R 1: e5 -> ok"), std::string::npos);      // DEVID
  EXPECT_NE(text.find("0x1E W 0a | 0x1E R 3: 48 34 33 -> ok"), std::string::npos);  // "H43"
  EXPECT_NE(text.find("0x53 W 32 | 0x53 R 6:"), std::string::npos);                // one burst DATAX0..DATAZ1
  EXPECT_NE(text.find("0x41 W -> "), std::string::npos);  // the probe's scan: an absent address NACKs
}

TEST(Angles, ProductMethodGivesTheEmulatedAttitudeWithTrueHeading) {
  // Ideal sensors at roll 20, pitch -35, heading 123: the aerospace angles and the
  // tilt-compensated, declination-corrected heading are the truth, to quantisation.
  auto r = run_command({imulab_binary(), "angles", "--bus", "sim", "--ideal", "--accel-offsets", "0,0,0",
                        "--attitude", "20,-35,123", "--count", "3", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("declination +1.22"), std::string::npos) << r.err;  // WMM2025, Teruel, 2026.0
  json j = json::parse(split_lines(r.out).back());
  // ±2 g 10-bit: half an LSB (2 mg) moves a tilt by ~0.15°; the heading inherits it.
  EXPECT_NEAR(j["roll_deg"].get<double>(), 20.0, 0.3);
  EXPECT_NEAR(j["pitch_deg"].get<double>(), -35.0, 0.3);
  EXPECT_NEAR(j["heading_deg"].get<double>(), 123.0, 0.5);
}

TEST(Angles, ThesisMethodExtendsTheTiltToAFullTurnAndQuantises) {
  auto r = run_command({imulab_binary(), "angles", "--bus", "sim", "--ideal", "--accel-offsets", "0,0,0",
                        "--attitude=-30,0,0", "--method",
                        "thesis", "--range", "360", "--quantise", "10", "--count", "2", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  json j = json::parse(split_lines(r.out).back());
  EXPECT_DOUBLE_EQ(j["angle_x_deg"].get<double>(), 330.0);  // -30° in 0..360, 10° steps
  EXPECT_DOUBLE_EQ(j["angle_y_deg"].get<double>(), 0.0);
  EXPECT_EQ(j["gyro_state"], "calibrating");  // the first 200 periods are the bias
}

namespace {
size_t csv_rows(const std::string& path) {
  std::ifstream in(path);
  size_t n = 0;
  for (std::string line; std::getline(in, line);) ++n;
  return n == 0 ? 0 : n - 1;  // header row
}
}  // namespace

TEST(RecordExport, EachSensorAtItsOwnRateIntoCsvAndHdf5) {
  const std::string dir = ::testing::TempDir() + "/imulab_record_e2e";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  auto r = run_command({imulab_binary(), "record", "--bus", "sim", "-o", dir + "/run.imu", "--duration", "5"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("wake-up lateness"), std::string::npos) << r.err;  // the loop's timing summary
  auto e = run_command({imulab_binary(), "export", dir + "/run.imu", "--csv", dir + "/csv", "--hdf5", dir + "/run.h5"});
  ASSERT_EQ(e.exit_code, 0) << e.err;
  // Output data rates of the thesis configuration: 100 Hz, 125 Hz (1 kHz / 8), 3 Hz; 5 s each.
  EXPECT_NEAR(static_cast<double>(csv_rows(dir + "/csv/accelerometer.csv")), 500.0, 1.0);
  EXPECT_NEAR(static_cast<double>(csv_rows(dir + "/csv/gyroscope.csv")), 625.0, 1.0);
  EXPECT_NEAR(static_cast<double>(csv_rows(dir + "/csv/magnetometer.csv")), 15.0, 1.0);
  EXPECT_TRUE(std::filesystem::exists(dir + "/run.h5"));
  std::ifstream in(dir + "/csv/accelerometer.csv");
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("t_s,raw_x,raw_y,raw_z,x_mps2,y_mps2,z_mps2", 0), 0u) << header;
}

// The header's register snapshot reads the HMC5883L's MR, which locks its
// data registers until all six are read (datasheet p.16): with no other
// chip to start in between, a snapshot that left them locked recorded no
// magnetometer sample at all.
TEST(RecordExport, AMagnetometerAloneIsRecordedAtItsRate) {
  const std::string dir = ::testing::TempDir() + "/imulab_record_mag_only";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  auto r = run_command({imulab_binary(), "record", "--bus", "sim", "--no-accel", "--no-gyro", "-o", dir + "/mag.imu",
                        "--duration", "5"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto e = run_command({imulab_binary(), "export", dir + "/mag.imu", "--csv", dir + "/csv"});
  ASSERT_EQ(e.exit_code, 0) << e.err;
  EXPECT_NEAR(static_cast<double>(csv_rows(dir + "/csv/magnetometer.csv")), 15.0, 1.0);  // 3 Hz for 5 s
}

TEST(RecordExport, ACutRecordingExportsWhatIsReadableAndNamesTheOffset) {
  const std::string dir = ::testing::TempDir() + "/imulab_record_cut";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  ASSERT_EQ(run_command({imulab_binary(), "record", "--bus", "sim", "-o", dir + "/run.imu", "--duration", "5"}).exit_code, 0);
  const auto size = std::filesystem::file_size(dir + "/run.imu");
  std::filesystem::resize_file(dir + "/run.imu", size * 2 / 3);  // power lost two thirds in
  auto e = run_command({imulab_binary(), "export", dir + "/run.imu", "--csv", dir + "/csv"});
  EXPECT_EQ(e.exit_code, 1) << e.err;
  EXPECT_NE(e.err.find("byte offset"), std::string::npos) << e.err;
  const size_t kept = csv_rows(dir + "/csv/accelerometer.csv");
  EXPECT_GT(kept, 100u);
  EXPECT_LT(kept, 500u);
}

TEST(RecordExport, RefusesToOverwriteWithoutBeingAsked) {
  const std::string path = ::testing::TempDir() + "/imulab_record_exists.imu";
  std::ofstream(path) << "precious";
  auto r = run_command({imulab_binary(), "record", "--bus", "sim", "-o", path, "--duration", "1"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find(path), std::string::npos) << r.err;
  std::ifstream in(path);
  std::string text;
  std::getline(in, text);
  EXPECT_EQ(text, "precious");
}

TEST(Calibrate, AccelOnTheVirtualRigRecoversTheInjectedScaleAndCrossAxis) {
  // The emulator's default ADXL345 errors (src/sim/physics.cpp): scale +3.5, +1.0, -0.5 %
  // (thesis Table 3 read as up/down), cross-axis 4, -3, 2 mrad.
  auto r = run_command({imulab_binary(), "calibrate", "accel", "--bus", "sim", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  json j = json::parse(r.out);
  const double scale[] = {1.035, 1.010, 0.995}, cross[] = {0.004, -0.003, 0.002};
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(j["scale"][i].get<double>(), scale[i], 0.002) << i;
    EXPECT_NEAR(j["misalignment"][i].get<double>(), cross[i], 0.001) << i;
  }
  EXPECT_LT(j["quality"]["residual_rms_mps2"].get<double>(), 0.01);
  EXPECT_GT(j["quality"]["raw_residual_rms_mps2"].get<double>(), 0.1);
}

TEST(Calibrate, MagOnTheVirtualRigUndoesTheIronAndWritesAFile) {
  const std::string path = ::testing::TempDir() + "/imulab_mag_cal.toml";
  std::remove(path.c_str());
  auto r = run_command({imulab_binary(), "calibrate", "mag", "--bus", "sim", "--json", "--out", path});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  json j = json::parse(r.out);
  EXPECT_EQ(j["method"], "ellipsoid-3d");
  // Seen by the chip: soft iron diag(1.0291, 0.9724, 1) (thesis Table 6) times the HMC5883L's
  // scale errors (1.01, 0.99, 1); the fit's soft iron undoes it.
  EXPECT_NEAR(j["soft_iron"][0][0].get<double>() * 1.0291 * 1.01, 1.0, 0.003);
  EXPECT_NEAR(j["soft_iron"][1][1].get<double>() * 0.9724 * 0.99, 1.0, 0.003);
  // Hard iron (thesis Table 5, alpha and beta in µT) through the same scale.
  EXPECT_NEAR(j["hard_iron"][0].get<double>(), -10.86525 * 1.01, 0.15);
  EXPECT_NEAR(j["hard_iron"][1].get<double>(), -5.28995 * 0.99, 0.15);
  EXPECT_LT(j["quality"]["heading_error_deg"].get<double>(), 0.5);
  std::ifstream in(path);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("[mag]"), std::string::npos);
  EXPECT_NE(text.find("hard_iron_uT"), std::string::npos);
}

TEST(Calibrate, ThesisMinMaxOnALevelTurn) {
  auto r = run_command({imulab_binary(), "calibrate", "mag", "--bus", "sim", "--method", "thesis", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  json j = json::parse(r.out);
  EXPECT_NEAR(j["alpha_uT"].get<double>(), -10.86525 * 1.01, 0.3);
  EXPECT_NEAR(j["beta_uT"].get<double>(), -5.28995 * 0.99, 0.3);
  EXPECT_NEAR(j["sigma"].get<double>(), (1.0291 * 1.01) / (0.9724 * 0.99), 0.01);
}

TEST(Run, LiveLinesAtTheDisplayRateAndTheLoopStatistics) {
  auto r = run_command({imulab_binary(), "run", "--bus", "sim", "--duration", "3", "--display", "0.5", "--stats"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto lines = split_lines(r.out);
  // A header, then one line per 0.5 s of sample time over 3 s.
  EXPECT_GE(lines.size(), 1u + 5u);
  EXPECT_LE(lines.size(), 1u + 7u);
  EXPECT_NE(r.err.find("wake-up lateness (us)"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("skipped periods"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("accelerometer: 300 samples"), std::string::npos) << r.err;  // 100 Hz × 3 s
  // The health of each sensor in the summary (a level board: nothing clipped, no fault).
  EXPECT_NE(r.err.find("accelerometer: 300 samples, 0 dropped, 0 errors, 0 saturated, 0 retried, 0 reconfigurations, 0 stalls, 0 stuck"),
            std::string::npos)
      << r.err;
}

TEST(Run, PeriodSetsTheLoopPeriodAndRefusesOneThatWouldLoseSamples) {
  // The thesis's loop at 0.05 s instead of 0.1 s: 2 s of it is 40 cycles, one sample of each
  // fast chip per cycle.
  auto thesis = run_command({imulab_binary(), "run", "--bus", "sim", "--thesis-loop", "--period", "0.05",
                             "--duration", "2", "--display", "1", "--stats"});
  ASSERT_EQ(thesis.exit_code, 0) << thesis.err;
  EXPECT_NE(thesis.err.find("loop: period 50.000 ms, 40 cycles"), std::string::npos) << thesis.err;
  EXPECT_NE(thesis.err.find("accelerometer: 40 samples"), std::string::npos) << thesis.err;
  EXPECT_NE(thesis.err.find("gyroscope: 40 samples"), std::string::npos) << thesis.err;
  // Multi-rate at 1 ms: every chip still at its own rate (100 Hz accelerometer).
  auto fast =
      run_command({imulab_binary(), "run", "--bus", "sim", "--period", "0.001", "--duration", "1", "--stats"});
  ASSERT_EQ(fast.exit_code, 0) << fast.err;
  // A cycle that drains the FIFO takes more than 1 ms of I2C at 100 kHz: the periods it
  // covers are skipped and counted, never made up. Every period either ran or was skipped.
  std::smatch m;
  ASSERT_TRUE(std::regex_search(fast.err, m, std::regex(R"(loop: period 1\.000 ms, (\d+) cycles)"))) << fast.err;
  const int cycles = std::stoi(m[1]);
  ASSERT_TRUE(std::regex_search(fast.err, m, std::regex(R"(skipped periods (\d+))"))) << fast.err;
  EXPECT_NEAR(cycles + std::stoi(m[1]), 1000, 1) << fast.err;
  EXPECT_NE(fast.err.find("accelerometer: 100 samples"), std::string::npos) << fast.err;
  // Multi-rate at 0.1 s would leave 11 of every 12.5 gyroscope samples unread: refused, in
  // one line that names the chip, its period and the way out.
  auto slow = run_command({imulab_binary(), "run", "--bus", "sim", "--period", "0.1", "--duration", "1"});
  EXPECT_EQ(slow.exit_code, 2) << slow.err;
  EXPECT_NE(slow.err.find("gyroscope's output period 8 ms"), std::string::npos) << slow.err;
  EXPECT_NE(slow.err.find("--thesis-loop reads every chip once per period"), std::string::npos) << slow.err;
  auto zero = run_command({imulab_binary(), "run", "--bus", "sim", "--period", "0"});
  EXPECT_EQ(zero.exit_code, 2) << zero.err;
  EXPECT_NE(zero.err.find("--period"), std::string::npos) << zero.err;
}

TEST(RecordExport, CtrlCClosesTheRecordingCleanly) {
  // Real time, so the signal lands mid-run; the file must end with its end block.
  const std::string dir = ::testing::TempDir() + "/imulab_record_sigint";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  auto r = run_command({imulab_binary(), "record", "--bus", "sim", "--realtime", "-o", dir + "/run.imu", "--duration",
                        "600"},
                       {}, 1500);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("wrote " + dir + "/run.imu"), std::string::npos) << r.err;
  auto e = run_command({imulab_binary(), "export", dir + "/run.imu", "--csv", dir + "/csv"});
  EXPECT_EQ(e.exit_code, 0) << e.err;  // complete: nothing cut, nothing damaged
  // At 100 Hz for at most the 1.5 s before the signal (start-up takes some of it): all kept.
  const size_t rows = csv_rows(dir + "/csv/accelerometer.csv");
  EXPECT_GT(rows, 30u);
  EXPECT_LE(rows, 151u);
}

// ------------------------------------------------- processing and replay --

namespace {

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// Per process: ctest runs each test in its own process, two at a time, and
// several use the same helper file (mag_calibration_file); a shared name let
// one test's fresh_dir delete another's calibration file mid-run.
std::string fresh_dir(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "/" + name + "." + std::to_string(::getpid());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

std::vector<std::string> with(std::vector<std::string> argv, const std::vector<std::string>& more) {
  argv.insert(argv.end(), more.begin(), more.end());
  return argv;
}

// A parameter file without the chosen filter's table is refused, not run on
// the defaults while the user believes the filter tuned.
TEST(Cli, FusionParamsWithoutTheFiltersTableIsRefused) {
  const std::string file = fresh_dir("imulab_fusion_params") + "/vqf_only.toml";
  std::ofstream(file) << "[vqf]\ntau_acc_s = 4.0\n";
  auto r = run_command({imulab_binary(), "angles", "--bus", "sim", "--count", "3", "--fusion", "madgwick",
                        "--fusion-params", file});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("no [madgwick] table for --fusion madgwick (the file has [vqf])"), std::string::npos) << r.err;
  auto ok = run_command({imulab_binary(), "angles", "--bus", "sim", "--count", "3", "--fusion", "vqf",
                         "--fusion-params", file});
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
}

// A magnetometer calibration of the default emulated stick (thesis Tables 5-6 iron), made by
// the program itself so the file is whatever `calibrate --out` writes today.
const std::string& mag_calibration_file() {
  static const std::string path = [] {
    const std::string p = fresh_dir("imulab_processing_cal") + "/cal.toml";
    auto r = run_command({imulab_binary(), "calibrate", "mag", "--bus", "sim", "--out", p});
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return p;
  }();
  return path;
}

double norm3(const json& v) { return std::hypot(v[0].get<double>(), v[1].get<double>(), v[2].get<double>()); }

}  // namespace

TEST(Replay, PrintsExactlyWhatTheLiveRunComputedForEachMethodWithAndWithoutCalibration) {
  // The issue's check: the live loop's processing (record --angles-out, a line per sample,
  // numbers round-trip exact) and the replay of the recording it made are the same bytes. The
  // board turns 40 °/s about z from 15 s: attitude, heading and gyro angles all change.
  struct Case {
    std::string method;
    bool calibrated;
    bool thesis_loop;
    double turn_start_s, duration_s;
    std::string fusion = "";
    double period_s = 0.1;  // the thesis loop's --period
  } cases[] = {
      {"product", false, false, 15, 20}, {"product", true, false, 15, 20}, {"thesis", false, false, 15, 20},
      {"thesis", true, false, 15, 20},   {"thesis", true, true, 21, 26},  // 200 × 0.1 s of bias first
      {"product", true, false, 15, 20, "vqf"},
      {"thesis", true, true, 15, 20, "", 0.05},  // the period travels in the header to the replay
  };
  const std::string dir = fresh_dir("imulab_replay_exact");
  for (const auto& c : cases) {
    const std::string name = c.method + (c.calibrated ? "_cal" : "") + (c.thesis_loop ? "_loop" : "") +
                             (c.fusion.empty() ? "" : "_" + c.fusion) + (c.period_s != 0.1 ? "_50ms" : "");
    std::vector<std::string> processing{"--method", c.method, "--display", "0"};
    std::vector<std::string> fusion;
    if (!c.fusion.empty()) fusion = {"--fusion", c.fusion};
    processing = with(processing, fusion);
    if (c.calibrated) processing = with(processing, {"--calibration", mag_calibration_file()});
    std::vector<std::string> rec{imulab_binary(), "record", "--bus", "sim", "-o", dir + "/" + name + ".imu",
                                 "--angles-out", dir + "/" + name + ".jsonl", "--duration",
                                 std::to_string(c.duration_s), "--turn", "z,40," + std::to_string(c.turn_start_s)};
    if (c.thesis_loop) rec = with(rec, {"--thesis-loop", "--period", std::to_string(c.period_s)});
    auto r = run_command(with(rec, processing));
    ASSERT_EQ(r.exit_code, 0) << name << ": " << r.err;
    // Replay takes the calibration from the recording's header by default.
    auto p = run_command(with(with({imulab_binary(), "replay", dir + "/" + name + ".imu", "--json"},
                                   {"--method", c.method, "--display", "0"}),
                              fusion));
    ASSERT_EQ(p.exit_code, 0) << name << ": " << p.err;
    const std::string live = read_file(dir + "/" + name + ".jsonl");
    EXPECT_TRUE(p.out == live) << name << ": replay differs from the live run";
    const auto lines = split_lines(p.out);
    // Every sample of every sensor: 100 + 125 + 3 Hz, or each of the three every 0.1 s.
    ASSERT_GT(lines.size(), c.thesis_loop ? size_t(2.0 * c.duration_s / c.period_s) : 4000u) << name;
    if (c.calibrated) {
      EXPECT_NE(p.err.find("calibration from the recording's header: cal.toml created "), std::string::npos) << p.err;
    }

    // The truth: 40 °/s for (duration − start) s about +z (anticlockwise from above) is that many
    // degrees on the gyro's z and as many off the heading (clockwise).
    const json last = json::parse(lines.back());
    const double turned = 40.0 * (c.duration_s - c.turn_start_s);
    EXPECT_EQ(last["gyro_state"], "integrating") << name;
    // The emulated ITG-3200's z sensitivity is 2 % high (src/sim/physics.cpp, default_gyro).
    // Left over: the bias change as the die warms, 5 °C·(1 − e^(−20 s/300 s)) = 0.32 °C at
    // 0.3 °/s/°C, ≤ 0.1 °/s over the ≤ 18.4 s integrated: ≤ 1.8° (0.2° more for noise); and
    // the samples catch the start and end of the turn to within one sample: rate · period.
    const double period_s = c.thesis_loop ? c.period_s : 0.008;
    EXPECT_NEAR(last["gyro_angle_deg"][2].get<double>(), turned * 1.02, 2.0 + 40.0 * 1.02 * period_s) << name;
    EXPECT_NEAR(std::remainder(last["rotated_deg"].get<double>() + turned, 360.0), 0.0,
                c.calibrated ? 2.0 : 45.0)  // uncorrected hard iron bends the heading by tens of degrees
        << name;
    if (!c.fusion.empty()) {
      // The fused orientation turned with the board: the heading of board x (counter-clockwise
      // from east, q·x̂ in ENU) changed by the 200° turned, between the turn's start and the end.
      const auto yaw_deg = [](const json& j) {
        const auto& q = j["fused"]["q_wxyz"];
        const Quat r(q[0].get<double>(), q[1].get<double>(), q[2].get<double>(), q[3].get<double>());
        const Vec3 x = r * Vec3::UnitX();
        return std::atan2(x.y(), x.x()) * 180.0 / M_PI;
      };
      const json* at_start = nullptr;
      std::vector<json> parsed;
      for (const auto& l : lines) parsed.push_back(json::parse(l));
      for (const auto& j : parsed)
        if (j.contains("fused") && j["t_s"].get<double>() >= c.turn_start_s) {
          at_start = &j;
          break;
        }
      ASSERT_TRUE(at_start != nullptr && last.contains("fused")) << name;
      EXPECT_NEAR(std::remainder(yaw_deg(last) - yaw_deg(*at_start) - turned, 360.0), 0.0, 3.0) << name;
    }
    // Calibrated: the soft iron scales the field to the WMM's 45.26 µT at Teruel (2026.0).
    for (size_t i = lines.size() - 200; i < lines.size(); ++i) {
      const json j = json::parse(lines[i]);
      if (j["sensor"] != "magnetometer") continue;
      if (c.calibrated) {
        EXPECT_NEAR(norm3(j["mag_uT"]), 45.26, 1.0) << name;
      } else {
        EXPECT_GT(std::abs(norm3(j["mag_uT"]) - 45.26), 2.0) << name;
      }
    }
  }
  // The emulator is seeded and runs in virtual time, so the product and product_cal recordings
  // hold the same samples and differ only in their headers' calibration: --no-calibration drops
  // it, --calibration puts it on a recording made without one.
  auto none = run_command({imulab_binary(), "replay", dir + "/product_cal.imu", "--json", "--display", "0",
                           "--no-calibration"});
  ASSERT_EQ(none.exit_code, 0) << none.err;
  EXPECT_NE(none.err.find("is not applied (--no-calibration)"), std::string::npos) << none.err;
  EXPECT_TRUE(none.out == read_file(dir + "/product.jsonl"));
  auto other = run_command({imulab_binary(), "replay", dir + "/product.imu", "--json", "--display", "0",
                            "--calibration", mag_calibration_file()});
  ASSERT_EQ(other.exit_code, 0) << other.err;
  EXPECT_TRUE(other.out == read_file(dir + "/product_cal.jsonl"));
}

TEST(Replay, ACutRecordingIsProcessedAsFarAsItIsReadableAndTheCutReported) {
  const std::string dir = fresh_dir("imulab_replay_cut");
  ASSERT_EQ(run_command({imulab_binary(), "record", "--bus", "sim", "-o", dir + "/run.imu", "--duration", "5",
                         "--angles-out", dir + "/live.jsonl", "--display", "0"})
                .exit_code,
            0);
  const auto live = split_lines(read_file(dir + "/live.jsonl"));
  std::filesystem::resize_file(dir + "/run.imu", std::filesystem::file_size(dir + "/run.imu") * 2 / 3);
  auto p = run_command({imulab_binary(), "replay", dir + "/run.imu", "--json", "--display", "0"});
  EXPECT_EQ(p.exit_code, 1) << p.err;
  EXPECT_NE(p.err.find("byte offset"), std::string::npos) << p.err;
  EXPECT_NE(p.err.find("every complete block processed"), std::string::npos) << p.err;
  const auto replayed = split_lines(p.out);
  // Every sample the reader recovers (export counts them independently) is processed, and the
  // processing up to the cut is the live run's.
  auto e = run_command({imulab_binary(), "export", dir + "/run.imu", "--csv", dir + "/csv"});
  EXPECT_EQ(e.exit_code, 1) << e.err;
  const size_t kept = csv_rows(dir + "/csv/accelerometer.csv") + csv_rows(dir + "/csv/magnetometer.csv") +
                      csv_rows(dir + "/csv/gyroscope.csv");
  EXPECT_EQ(replayed.size(), kept);
  ASSERT_GT(replayed.size(), 100u);
  ASSERT_LT(replayed.size(), live.size());
  for (size_t i = 0; i < replayed.size(); ++i) ASSERT_EQ(replayed[i], live[i]) << i;
}

TEST(Run, ShowsTheProcessingsAnglesLiveAndAsJson) {
  const std::vector<std::string> stick{"--bus", "sim", "--ideal", "--accel-offsets", "0,0,0", "--attitude",
                                       "20,-35,123", "--duration", "2"};
  auto j = run_command(with({imulab_binary(), "run", "--json"}, stick));
  ASSERT_EQ(j.exit_code, 0) << j.err;
  const auto lines = split_lines(j.out);
  ASSERT_GE(lines.size(), 4u);  // a line every 0.5 s of sample time, no header
  const json last = json::parse(lines.back());
  EXPECT_NEAR(last["roll_deg"].get<double>(), 20.0, 0.3);  // the ADXL345's half LSB, as in Angles above
  EXPECT_NEAR(last["pitch_deg"].get<double>(), -35.0, 0.3);
  EXPECT_NEAR(last["heading_deg"].get<double>(), 123.0, 0.5);
  EXPECT_NEAR(norm3(last["accel_mps2"]), 9.7988, 0.05);  // normal gravity at Teruel, 915 m
  auto a = run_command(with({imulab_binary(), "run", "--angles"}, stick));
  ASSERT_EQ(a.exit_code, 0) << a.err;
  EXPECT_NE(a.out.find("roll"), std::string::npos) << a.out;
  EXPECT_NE(a.out.find("heading"), std::string::npos) << a.out;
  EXPECT_NE(a.out.find("  123."), std::string::npos) << a.out;  // heading column
}

TEST(Angles, WmmOptionGivesTheDeclinationAtAPlaceAndDate) {
  // The emulated site is Teruel, 915 m, 2026.0 (src/sim/physics.hpp): --wmm there gives the
  // same declination and the true heading; elsewhere the heading moves by the difference of the
  // two declinations (each printed on stderr), since the field is still Teruel's.
  const std::vector<std::string> base{imulab_binary(), "angles", "--bus", "sim", "--ideal", "--accel-offsets", "0,0,0",
                                      "--attitude", "0,0,123", "--count", "2", "--json"};
  auto declination_of = [](const std::string& err) {
    const auto at = err.find("declination ");
    return at == std::string::npos ? NAN : std::stod(err.substr(at + 12));
  };
  auto teruel = run_command(with(base, {"--wmm", "40.412222,-1.106389,915,2026.0"}));
  ASSERT_EQ(teruel.exit_code, 0) << teruel.err;
  EXPECT_NE(teruel.err.find("from WMM2025 at 40.412222,-1.106389,915,2026.0: true headings"), std::string::npos)
      << teruel.err;
  EXPECT_NEAR(declination_of(teruel.err), 1.22, 0.005);  // as the emulated site's, Angles above
  const double h_teruel = json::parse(split_lines(teruel.out).back())["heading_deg"].get<double>();
  EXPECT_NEAR(h_teruel, 123.0, 0.5);
  auto reykjavik = run_command(with(base, {"--wmm", "64.15,-21.94,0,2027.5"}));
  ASSERT_EQ(reykjavik.exit_code, 0) << reykjavik.err;
  const double d_reykjavik = declination_of(reykjavik.err);
  EXPECT_LT(d_reykjavik, -5.0);  // Iceland: several degrees west
  const double h_reykjavik = json::parse(split_lines(reykjavik.out).back())["heading_deg"].get<double>();
  EXPECT_NEAR(h_reykjavik - h_teruel, d_reykjavik - declination_of(teruel.err), 1e-3);
  // The thesis's 2016 is outside WMM2025: a usage error naming the model, as is a malformed place.
  auto old = run_command(with(base, {"--wmm", "40.41,-1.11,915,2016.4"}));
  EXPECT_EQ(old.exit_code, 2);
  EXPECT_NE(old.err.find("WMM2025"), std::string::npos) << old.err;
  auto bad = run_command(with(base, {"--wmm", "40.41"}));
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("must be LAT,LON[,HEIGHT_M[,YEAR]]"), std::string::npos) << bad.err;
  auto both = run_command(with(base, {"--wmm", "40.41,-1.11", "--declination", "1"}));
  EXPECT_EQ(both.exit_code, 2) << both.err;
}

TEST(Angles, ThesisGyroRoundingLosesASlowTurnOnTheEmulatorEntirely) {
  // Ideal stick, still for the thesis's 200 bias periods (20 s), then a turntable at 3 °/s about
  // board z from the emulator's 25 s (the first line comes a little after its power-on): 0.3° per
  // 0.1 s period, under the rounding's 0.5° (SPEC §4.7). From line 260 to line 300 (4 s, well
  // inside the turn) the board turns 12° (truth); the rounded angle has not moved at all.
  const std::vector<std::string> base{imulab_binary(), "angles", "--bus", "sim", "--ideal", "--method", "thesis",
                                      "--turn", "z,3,25", "--count", "301", "--json"};
  auto z_between = [](const std::string& out) -> double {
    const auto lines = split_lines(out);
    EXPECT_EQ(lines.size(), 301u);
    if (lines.size() != 301u) return NAN;
    const json a = json::parse(lines[260]), b = json::parse(lines[300]);
    EXPECT_NEAR(b["t_s"].get<double>() - a["t_s"].get<double>(), 4.0, 1e-9);
    return b["gyro_angle_deg"][2].get<double>() - a["gyro_angle_deg"][2].get<double>();
  };
  auto plain = run_command(base);
  auto rounded = run_command(with(base, {"--gyro-rounding"}));
  ASSERT_EQ(plain.exit_code, 0) << plain.err;
  ASSERT_EQ(rounded.exit_code, 0) << rounded.err;
  // Unrounded: 12°, to the ITG-3200's 1 LSB (1/14.375 °/s) over 4 s.
  EXPECT_NEAR(z_between(plain.out), 12.0, 0.3);
  EXPECT_EQ(z_between(rounded.out), 0.0);
  EXPECT_EQ(json::parse(split_lines(rounded.out).back())["gyro_angle_deg"][2].get<double>(), 0.0);
  // Faster than 5 °/s it does move, one whole degree a period: 8 °/s (0.8°) reads as 10 °/s.
  auto fast = run_command({imulab_binary(), "angles", "--bus", "sim", "--ideal", "--method", "thesis", "--turn",
                           "z,8,25", "--count", "301", "--json", "--gyro-rounding"});
  ASSERT_EQ(fast.exit_code, 0) << fast.err;
  EXPECT_EQ(z_between(fast.out), 40.0);  // truth 32°
}

TEST(Angles, TheCalibrationFileCorrectsTheHardAndSoftIron) {
  // Default stick (iron of thesis Tables 5-6), level, heading 0: the raw heading is bent by the
  // iron; the calibration from `calibrate mag` brings it back to the truth.
  const std::vector<std::string> base{imulab_binary(), "angles", "--bus", "sim", "--count", "3", "--json"};
  auto raw = run_command(base);
  auto cal = run_command(with(base, {"--calibration", mag_calibration_file()}));
  ASSERT_EQ(raw.exit_code, 0) << raw.err;
  ASSERT_EQ(cal.exit_code, 0) << cal.err;
  const double raw_h = json::parse(split_lines(raw.out).back())["heading_deg"].get<double>();
  const double cal_h = json::parse(split_lines(cal.out).back())["heading_deg"].get<double>();
  EXPECT_GT(std::abs(raw_h), 5.0);
  // The thesis-configured stick's noise, tilt of the uncorrected accelerometer (~0.5°) and fit.
  EXPECT_NEAR(cal_h, 0.0, 1.5);
  auto help = run_command({imulab_binary(), "angles", "--help"});
  EXPECT_NE(help.out.find("iron correction"), std::string::npos);
}

TEST(Replay, BadInputIsOneLineAndExitStatusTwo) {
  auto missing = run_command({imulab_binary(), "replay", "/nonexistent/run.imu"});
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("/nonexistent/run.imu"), std::string::npos) << missing.err;
  auto turn = run_command({imulab_binary(), "run", "--bus", "sim", "--turn", "q,40", "--duration", "1"});
  EXPECT_EQ(turn.exit_code, 2);
  EXPECT_NE(turn.err.find("--turn 'q,40' names no board axis"), std::string::npos) << turn.err;
  const std::string notrec = ::testing::TempDir() + "/imulab_not_a_recording.imu";
  std::ofstream(notrec) << "not a recording";
  auto bad = run_command({imulab_binary(), "replay", notrec});
  EXPECT_EQ(bad.exit_code, 2) << bad.err;
  EXPECT_NE(bad.err.find(notrec), std::string::npos) << bad.err;
  auto both = run_command({imulab_binary(), "replay", notrec, "--calibration", mag_calibration_file(),
                           "--no-calibration"});
  EXPECT_EQ(both.exit_code, 2);
  EXPECT_NE(both.err.find("excludes"), std::string::npos) << both.err;
}

TEST(Replay, ViaTheReplayBusTheDriversReadBackWhatWasRecorded) {
  // The drivers re-acquire the recording from a bus serving its counts (src/replay): the same
  // values, interleaved as recorded, so the processing is the same; only the time stamps may
  // move, by less than the sensor's output period (src/replay/README.md, fidelity).
  const std::string dir = fresh_dir("imulab_replay_bus");
  ASSERT_EQ(run_command({imulab_binary(), "record", "--bus", "sim", "-o", dir + "/run.imu", "--duration", "5",
                         "--turn", "x,20,2"})
                .exit_code,
            0);
  auto direct = run_command({imulab_binary(), "replay", dir + "/run.imu", "--json", "--display", "0"});
  auto bus = run_command({imulab_binary(), "replay", dir + "/run.imu", "--json", "--display", "0", "--via-bus"});
  ASSERT_EQ(direct.exit_code, 0) << direct.err;
  ASSERT_EQ(bus.exit_code, 0) << bus.err;
  EXPECT_NE(bus.err.find("re-acquired"), std::string::npos) << bus.err;
  const auto a = split_lines(direct.out), b = split_lines(bus.out);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GT(a.size(), 1000u);
  for (size_t i = 0; i < a.size(); ++i) {
    json ja = json::parse(a[i]), jb = json::parse(b[i]);
    const std::string sensor = ja["sensor"];
    const double period_s = sensor == "accelerometer" ? 0.01 : sensor == "gyroscope" ? 0.008 : 1.0 / 3.0;
    EXPECT_LT(std::abs(ja["t_s"].get<double>() - jb["t_s"].get<double>()), period_s) << i;
    ja.erase("t_s");
    jb.erase("t_s");
    ASSERT_EQ(ja, jb) << i;
  }
}
