// The fault-injection soak (issue 9): a seeded schedule of NACKs, timeouts,
// chip resets, stuck data, masked data-ready bits, saturation and a passing
// magnet on the emulated stick, acquired into recordings in virtual time.
// The short version runs here; IMULAB_SOAK_SECONDS (and IMULAB_SOAK_SEED)
// make it the long one (README.md).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <unistd.h>

#include "soak.hpp"

using namespace imulab;
using namespace imulab::soak;
using devices::SensorId;
using devices::sensor_index;

namespace {

double env_or(const char* name, double fallback) {
  const char* v = std::getenv(name);
  return v != nullptr && *v != '\0' ? std::strtod(v, nullptr) : fallback;
}

std::string scratch(const char* name) {
  auto dir = std::filesystem::temp_directory_path() / (std::string("imulab-soak-") + name + "-" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  return dir.string();
}

// The mapping fault -> counter (README.md), checked over the whole run.
void expect_every_fault_counted(const SoakReport& r) {
  for (SensorId id : {SensorId::Accel, SensorId::Gyro, SensorId::Mag}) {
    const size_t s = sensor_index(id);
    const auto& f = r.sensor[s];
    const auto& fired = r.fired[s];
    const char* name = devices::sensor_name(id);
    const uint64_t one_transfer = fired[size_t(FaultKind::Nack)] + fired[size_t(FaultKind::Timeout)];
    // Each NACK or timeout fails exactly one transfer: the driver's
    // bus_errors, and one failed read or re-check in the acquisition.
    EXPECT_EQ(f.bus_errors, one_transfer) << name;
    EXPECT_EQ(f.errors, one_transfer) << name;
    // Each reset found by the re-check and the chip configured again.
    EXPECT_EQ(f.reconfigurations, fired[size_t(FaultKind::Reset)]) << name;
    EXPECT_EQ(f.config_mismatches_after, 0u) << name << ": registers differ from the configuration at the end";
    // Each frozen data run seen once; each silenced data-ready bit once (a
    // reset into standby may add a stall of its own, never more than one).
    EXPECT_EQ(f.stuck, fired[size_t(FaultKind::StuckData)]) << name;
    EXPECT_GE(f.stalls, fired[size_t(FaultKind::ReadyMasked)]) << name;
    EXPECT_LE(f.stalls, fired[size_t(FaultKind::ReadyMasked)] + fired[size_t(FaultKind::Reset)]) << name;
    // The recording holds exactly what the acquisition pushed.
    EXPECT_EQ(f.recorded, f.pushed) << name;
    // The chip's rate x the recorded span, less what the faults that fired
    // can have destroyed (their bound, README.md), is what was recorded.
    const int64_t missing = f.expected - int64_t(f.recorded);
    EXPECT_GE(missing, -2) << name;
    EXPECT_LE(missing, f.destroyed_bound) << name;
  }
  EXPECT_TRUE(r.recordings_complete);
  EXPECT_TRUE(r.unmatched.empty());
  EXPECT_TRUE(r.problems.empty());
}

}  // namespace

TEST(Soak, SeededFaultsInVirtualTimeAreAllCountedAndTheRecordingIsWhole) {
  SoakConfig c;
  c.seed = static_cast<uint64_t>(env_or("IMULAB_SOAK_SEED", 7));
  c.duration = from_seconds(env_or("IMULAB_SOAK_SECONDS", 600.0));
  c.mean_episode_gap = from_seconds(env_or("IMULAB_SOAK_EPISODE_GAP_S", 5.0));
  c.directory = scratch("faults");
  const SoakReport r = run_soak(c);
  std::printf("%s", r.to_string().c_str());
  expect_every_fault_counted(r);
  // Every kind of fault happened at least once.
  for (size_t k = 0; k < kFaultKinds; ++k) EXPECT_GE(r.injected[k], 1u) << fault_name(static_cast<FaultKind>(k));
  // Memory flat: after the warm-up the resident set grows by at most 1 MiB.
  EXPECT_GT(r.rss_after_warmup_kib, 0);
  if (IMULAB_MEMORY_IS_MEASURABLE) {
    EXPECT_LE(r.rss_max_kib - r.rss_after_warmup_kib, 1024);
  }
  std::filesystem::remove_all(c.directory);
}

TEST(Soak, WithoutFaultsNothingIsCountedAndNothingIsLost) {
  // The detectors (stalls, stuck runs) and the gap count do not fire on a
  // healthy stick: what they count in the run above is the faults.
  SoakConfig c;
  c.seed = 11;
  c.duration = from_seconds(120.0);
  c.inject = false;
  c.directory = scratch("clean");
  const SoakReport r = run_soak(c);
  std::printf("%s", r.to_string().c_str());
  for (const auto& f : r.sensor) {
    EXPECT_EQ(f.errors + f.bus_errors + f.reconfigurations + f.stalls + f.stuck + f.saturated, 0u);
    // The accelerometer's first drain may report one overrun from before
    // the acquisition began (bypass until initialise() switched it to stream
    // mode; see tests/runtime/test_acquisition.cpp); none after.
    EXPECT_LE(f.overflows, &f == &r.sensor[sensor_index(SensorId::Accel)] ? 1u : 0u);
    EXPECT_EQ(f.lost_in_gaps, 0u);
    EXPECT_EQ(f.late_stamps, 0u);
    EXPECT_EQ(f.recorded, f.pushed);
    EXPECT_NEAR(double(f.recorded), double(f.expected), 1.0);
    EXPECT_GT(f.recorded, 0u);
  }
  // 100 Hz, 125 Hz, 15 Hz for 120 s.
  EXPECT_NEAR(double(r.sensor[sensor_index(SensorId::Accel)].recorded), 12000.0, 3.0);
  EXPECT_NEAR(double(r.sensor[sensor_index(SensorId::Gyro)].recorded), 15000.0, 3.0);
  EXPECT_NEAR(double(r.sensor[sensor_index(SensorId::Mag)].recorded), 1800.0, 3.0);
  EXPECT_TRUE(r.recordings_complete);
  EXPECT_TRUE(r.problems.empty());
  std::filesystem::remove_all(c.directory);
}
