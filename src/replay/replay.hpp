// Replay of a recording through the drivers (issue 3: "an emulated bus that
// serves the recorded bytes, so drivers and estimators can be tested on
// recorded sessions"): the recording's chips answer on a ReplayBus
// (replay_bus.hpp), the stick is opened on it as `imulab record` opens it,
// and runtime::Acquisition re-acquires every recorded sample in virtual time.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/result.hpp"
#include "devices/sample.hpp"
#include "record/recording.hpp"
#include "runtime/acquisition.hpp"

namespace imulab::replay {

// Header `extra` key naming the schedule a recording was made with, and its
// two values (runtime::Schedule::WhenDue, runtime::Schedule::EveryCycle).
inline constexpr const char* kScheduleKey = "acquisition_schedule";
const char* schedule_name(runtime::Schedule s);  // "multi-rate" | "thesis"
Result<runtime::Schedule> parse_schedule(const std::string& name);
// The schedule the header's extra names; std::nullopt when it names none.
// An error (naming the key and value) when it names an unknown one.
Result<std::optional<runtime::Schedule>> recorded_schedule(const record::Header& header);
// Header `extra` key with the loop's period in seconds (`--period`). Older
// recordings lack it: their period is the schedule's default.
inline constexpr const char* kPeriodKey = "acquisition_period_s";
// The schedule (default multi-rate) and period the recording's loop ran
// with. An error (naming key and value) for an unknown schedule or a period
// that is not a positive number of seconds.
Result<runtime::AcquisitionConfig> recorded_loop(const record::Header& header);

struct ReacquireOptions {
  std::optional<runtime::Schedule> schedule;  // default: the header's extra
                                              // ("acquisition_schedule" = "multi-rate"|"thesis"),
                                              // else multi-rate
};

struct Reacquired {
  // What the drivers read back, in order, with the recording's time line
  // (the replay's virtual clock less ReplayBus::shift()).
  std::vector<devices::SensorSample> samples;
  runtime::AcquisitionCounters counters;
  std::vector<std::string> notes;  // e.g. configuration differences
};

// Opens the stick on a ReplayBus of the recording (devices::probe_sensor_stick,
// devices::SensorStick::open with the driver configuration its register
// snapshot describes), runs runtime::Acquisition under runtime::PeriodicExecutor
// in virtual time until every recorded sample has been read (or a second
// after the last one was due), and returns what was acquired.
// Errors: a header without chips, a chip the replay cannot serve (which, and
// why), samples out of time order, drivers that would configure the chips
// otherwise than the snapshot says.
Result<Reacquired> reacquire(const record::Header& header, const std::vector<devices::SensorSample>& recorded,
                             const ReacquireOptions& options = {});

}  // namespace imulab::replay
