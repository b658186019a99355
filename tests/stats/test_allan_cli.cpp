// imulab allan end to end: a static recording of the emulated stick made by
// imulab record, analysed by imulab allan; the fitted gyro noise density
// against the emulator's injected one (known truth: src/sim/physics.cpp
// default_gyro, converted to Allan terms by emulated_gyro_truth.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>

#include "emulated_gyro_truth.hpp"
#include "run_command.hpp"

using imulab::testing::imulab_binary;
using imulab::testing::run_command;

namespace {

// The recorder's ITG-3200 settings (devices/itg3200 Config defaults, the
// thesis's): 125 Hz output, 5 Hz DLPF, 14.375 LSB per °/s; the emulator's
// default noise density 0.03 °/s/√Hz on every axis.
constexpr double kRadPerDeg = 3.14159265358979323846 / 180.0;
constexpr double kNoiseDensity = 0.03 * kRadPerDeg;
constexpr double kDlpf_hz = 5.0;
constexpr double kTau0_s = 0.008;
constexpr double kLsb = kRadPerDeg / 14.375;

std::string recording(const std::string& name, const std::string& seconds) {
  const std::string dir = ::testing::TempDir() + "/imulab_allan_e2e";
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/" + name;
  std::filesystem::remove(path);
  auto r = run_command({imulab_binary(), "record", "--bus", "sim", "-o", path, "--duration", seconds});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return path;
}

}  // namespace

TEST(AllanCli, StaticRecordingGivesTheEmulatorsNoiseDensity) {
  const std::string path = recording("static60.imu", "60");
  // From τ = 0.3 s (≈ 10 DLPF time constants): with a minute of data the
  // default (1.5 s) leaves too few white-noise points for N to win over Q.
  const std::string yaml = path + ".kalibr.yaml";
  auto r = run_command({imulab_binary(), "allan", path, "--json", "--min-tau", "0.3", "--yaml", yaml});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["sensor"], "gyroscope");
  EXPECT_NEAR(j["tau0_s"].get<double>(), kTau0_s, 1e-12);
  const double truth = imulab::testing::emulated_gyro_white_allan(kNoiseDensity, kDlpf_hz, kTau0_s, kLsb);
  ASSERT_EQ(j["axes"].size(), 3u);
  for (const auto& axis : j["axes"]) {
    const auto& n = axis["terms"]["white_N"];
    ASSERT_TRUE(n["resolved"].get<bool>()) << axis["axis"];
    const double value = n["value"].get<double>(), u = n["uncertainty"].get<double>();
    EXPECT_NEAR(value, truth, 2.0 * u) << axis["axis"] << ": N " << value << " ± " << u << ", truth " << truth;
    EXPECT_LT(u, 0.1 * truth) << axis["axis"];  // a minute pins N to a few per cent
    // The curve itself: the τ = 1 s point's interval holds the white-noise line.
    for (const auto& p : axis["points"])
      if (std::abs(p["tau_s"].get<double>() - 1.0) < 1e-9) {
        EXPECT_LT(p["low"].get<double>(), truth * 1.03) << axis["axis"];
        EXPECT_GT(p["high"].get<double>(), truth * 0.97) << axis["axis"];
      }
  }

  // The Kalibr file carries, per sensor, the largest density over the axes (what a
  // filter tuned by it must assume), in continuous-time SI units.
  std::ifstream in(yaml);
  std::stringstream text;
  text << in.rdbuf();
  const auto key = [&](const std::string& name) {
    std::smatch m;
    const std::string t = text.str();
    EXPECT_TRUE(std::regex_search(t, m, std::regex(name + R"(: ([-+0-9.e]+))"))) << name << "\n" << t;
    return m.empty() ? NAN : std::stod(m[1]);
  };
  double largest_n = 0.0, its_u = 0.0;
  for (const auto& axis : j["axes"])
    if (axis["terms"]["white_N"]["value"].get<double>() > largest_n) {
      largest_n = axis["terms"]["white_N"]["value"].get<double>();
      its_u = axis["terms"]["white_N"]["uncertainty"].get<double>();
    }
  EXPECT_NEAR(key("gyroscope_noise_density"), largest_n, 1e-6 * largest_n);
  EXPECT_NEAR(key("gyroscope_noise_density"), truth, 3.0 * its_u);
  EXPECT_NEAR(key("update_rate"), 125.0, 1e-9);
  // The accelerometer: the emulator draws white noise of density ND over the ADXL345's
  // bandwidth, ODR/2 (datasheet p. 14), once per 10 ms sample, and rounds to 256 LSB/g
  // (±2 g, p. 3): N = sqrt(ND²·ODR/2·τ0 + LSB²/12·τ0). Its z axis is the noisiest,
  // 1.5 mg/√Hz (src/sim/physics.cpp default_accel).
  const double g = 9.80665, tau0 = 0.01, lsb = g / 256.0, nd_z = 1.5e-3 * g;
  const double accel_truth = std::sqrt(nd_z * nd_z * 50.0 * tau0 + lsb * lsb / 12.0 * tau0);
  EXPECT_NEAR(key("accelerometer_noise_density"), accel_truth, 0.05 * accel_truth);
}

TEST(AllanCli, YamlAndTextOutput) {
  const std::string path = recording("static20.imu", "20");
  const std::string yaml = ::testing::TempDir() + "/imulab_allan_e2e/imu.yaml";
  std::filesystem::remove(yaml);
  auto r = run_command({imulab_binary(), "allan", path, "--yaml", yaml});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("white N (random walk)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("axis z"), std::string::npos);
  std::ifstream in(yaml);
  std::stringstream text;
  text << in.rdbuf();
  for (const char* key : {"gyroscope_noise_density:", "gyroscope_random_walk:", "accelerometer_noise_density:",
                          "accelerometer_random_walk:", "update_rate: 125"})
    EXPECT_NE(text.str().find(key), std::string::npos) << key << "\n" << text.str();
}

TEST(AllanCli, MemoryIsBoundedByTheSamplesAnalysedNotByTheFile) {
  // The stated bound (README "Resource bounds"): peak resident memory at most
  // 16 MiB + 100 bytes per sample of the sensors analysed. Ten minutes of the stick
  // (9 MB of recording), gyroscope analysed and, for --yaml, the accelerometer too:
  // 75 000 + 60 000 samples, a bound of 30 MB. Loading the whole recording
  // (RecordingReader::open) took 61 MB here.
  const std::string path = recording("static600.imu", "600");
  const std::string yaml = path + ".kalibr.yaml";
  auto r = run_command({imulab_binary(), "allan", path, "--json", "--yaml", yaml});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  const double gyro_samples = j["samples"].get<double>();
  EXPECT_NEAR(gyro_samples, 600.0 * 125.0, 10.0);
  const double analysed = gyro_samples * (1.0 + 100.0 / 125.0);  // and the 100 Hz accelerometer's
  const double bound_kb = 16.0 * 1024.0 + 100.0 * analysed / 1024.0;
  EXPECT_GT(r.max_rss_kb, 0);
  if (IMULAB_MEMORY_IS_MEASURABLE) {
    EXPECT_LE(static_cast<double>(r.max_rss_kb), bound_kb) << "peak " << r.max_rss_kb << " kB";
  }
  std::printf("allan, 600 s: peak %ld kB, bound %.0f kB, recording %ju bytes\n", r.max_rss_kb, bound_kb,
              static_cast<uintmax_t>(std::filesystem::file_size(path)));
}

TEST(AllanCli, BadInputIsAClearError) {
  const std::string path = recording("short.imu", "2");
  auto shortr = run_command({imulab_binary(), "allan", path});
  EXPECT_EQ(shortr.exit_code, 2);
  EXPECT_NE(shortr.err.find("too short"), std::string::npos) << shortr.err;
  EXPECT_NE(shortr.err.find(path), std::string::npos) << shortr.err;
  auto sensor = run_command({imulab_binary(), "allan", path, "--sensor", "thermometer"});
  EXPECT_EQ(sensor.exit_code, 2);
  EXPECT_NE(sensor.err.find("thermometer"), std::string::npos) << sensor.err;
  const std::string junk = ::testing::TempDir() + "/imulab_allan_e2e/junk.imu";
  std::ofstream(junk) << "not a recording";
  auto bad = run_command({imulab_binary(), "allan", junk});
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.err.find("junk.imu"), std::string::npos) << bad.err;
}
