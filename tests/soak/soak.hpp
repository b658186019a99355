// The fault-injection soak (issue 9): the emulated stick acquired for hours
// of virtual time, Acquisition -> ring -> recording, with a seeded random
// schedule of faults; a ledger of what was injected and the checks that
// every fault shows up where it must. See README.md here for the mapping,
// the tolerances and how to run the long version.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/time.hpp"
#include "devices/sample.hpp"

namespace imulab::soak {

enum class FaultKind : uint8_t {
  Nack,          // the chip does not acknowledge one transfer
  Timeout,       // one transfer times out
  Reset,         // the chip is power-cycled: back to its reset registers
  StuckData,     // its data registers frozen for a while
  ReadyMasked,   // its data-ready bit (accelerometer: FIFO entry count) reads 0 for a while
  Saturation,    // accelerometer shock beyond ±2 g, or gyroscope turn beyond ±2000 °/s
  Magnet,        // a magnet passing by: the magnetometer overflows
};
inline constexpr size_t kFaultKinds = 7;
const char* fault_name(FaultKind k);

struct Fault {
  FaultKind kind;
  devices::SensorId sensor;
  Nanos start{0};     // from the start of the acquisition
  Nanos duration{0};  // 0 for the one-transfer faults
};

struct SoakConfig {
  uint64_t seed = 1;
  Nanos duration = from_seconds(300.0);  // virtual time acquired
  std::string directory;                 // where the recordings go (one per segment)
  Nanos segment = from_seconds(3600.0);  // a recording per this much virtual time
  // Mean time between faults of each kind (exponential gaps). Episodes
  // (reset, stuck, masked, saturation, magnet) never overlap each other and
  // are kSettle apart, so each one's traces can be told apart.
  Nanos mean_point_gap = from_seconds(2.0);    // NACK, timeout (each)
  Nanos mean_episode_gap = from_seconds(20.0); // between episodes
  bool inject = true;                          // false: the same run without faults
};

struct SensorFigures {
  uint64_t pushed = 0;         // samples the acquisition put in the ring
  uint64_t recorded = 0;       // samples read back from the recordings
  uint64_t lost_in_gaps = 0;   // samples missing between recorded ones (from the time stamps)
  uint64_t unexplained_gaps = 0;  // gaps outside every fault's window
  uint64_t late_stamps = 0;    // samples stamped 1.5-1.75 periods after the one before (jitter, not loss)
  int64_t expected = 0;        // rate x span + 1
  // The most samples the faults that fired on this chip can have destroyed
  // (README.md): expected - recorded must lie in [-2, this].
  int64_t destroyed_bound = 0;
  uint64_t saturated = 0, overflows = 0, stalls = 0, stuck = 0, errors = 0;
  uint64_t bus_errors = 0, reconfigurations = 0, config_mismatches_after = 0;
};

struct SoakReport {
  std::vector<Fault> ledger;                    // every fault scheduled
  std::array<uint64_t, kFaultKinds> injected{}; // ... and those that fired, per kind
  // Per sensor (sensor_index) and kind: faults that fired.
  std::array<std::array<uint64_t, kFaultKinds>, devices::kSensorCount> fired{};
  std::array<SensorFigures, devices::kSensorCount> sensor{};
  // Episodes whose trace was not found (see README: the mapping).
  std::vector<std::string> unmatched;
  uint64_t recordings = 0;
  bool recordings_complete = true;   // every file: end block, no damage, CRCs good
  std::vector<std::string> problems; // what failed, one line each
  int64_t rss_start_kib = 0, rss_after_warmup_kib = 0, rss_max_kib = 0, rss_end_kib = 0;
  double wall_s = 0.0;
  std::string to_string() const;
};

SoakReport run_soak(const SoakConfig& config);

}  // namespace imulab::soak
