// One experiment's data: the emulated stick follows the plan in virtual
// time, the runtime's Acquisition reads it (the thesis's 0.1 s loop or the
// multi-rate one), and every sample goes into a crash-safe recording
// (src/record) at DIR/recordings/<experiment>.imrec with the plan in its
// header. The analysis always reads the recording back, so a live run, a
// resumed one and `--from` analyse the very same samples.
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/result.hpp"
#include "record/recording.hpp"
#include "sim/stick.hpp"
#include "study/plan.hpp"

namespace imulab::study {

struct AcquireSpec {
  bool thesis_loop = true;         // the thesis's 0.1 s loop (SPEC §1), else multi-rate at each chip's rate
  uint8_t gyro_rate_divider = 7;   // ITG-3200 SMPLRT_DIV: 7 → 125 Hz (thesis), 99 → 10 Hz
  double mag_rate_hz = 3.0;        // HMC5883L output rate (thesis: 3 Hz)
};

// "what fraction of this experiment's virtual time is done" (0..1).
using ProgressFn = std::function<void(double fraction)>;

// Header keys of a study recording.
inline constexpr const char* kExperimentKey = "study_experiment";
inline constexpr const char* kPlanKey = "study_plan";
inline constexpr const char* kSpecKey = "study_acquisition";

// Records `plan` on an emulated stick configured by `config` into `path`
// (replacing a cut file left by an interrupted run). Errors name the file.
Status acquire_emulated(const std::string& path, const std::string& experiment, const Plan& plan,
                        const sim::StickConfig& config, const AcquireSpec& spec, const ProgressFn& progress,
                        const std::string& identity = "");

// One sample as the analyses keep it: what they read of a record (sensor,
// time, SI value, flags, die temperature), 48 bytes where a
// record::SampleRecord takes 144 (its raw counts, health counters and
// sequence number are not used by any analysis). A recording is held in
// these, so a study's memory is about its file's size, not 3× that
// (README "Memory").
struct StudySample {
  Nanos t{0};
  Vec3 value = Vec3::Zero();       // SI, as recorded (NaN only on an overflowed axis)
  double temperature_c = std::nan("");  // the gyroscope's die temperature; NaN: none (the file's is finite)
  uint32_t flags = 0;              // devices::SampleFlag
  record::SensorId sensor = record::SensorId::Accel;

  bool saturated() const { return (flags & (devices::kSaturatedX | devices::kSaturatedY | devices::kSaturatedZ)) != 0; }
  static StudySample from(const record::SampleRecord& r);
  // Back to the record the processing takes (raw counts and counters zero).
  record::SampleRecord record() const;
};

// A study recording read back.
struct Loaded {
  std::string path;
  std::string experiment;
  record::Header header;
  std::vector<StudySample> samples;  // every sample of every valid block, in file order
  Plan plan;
  AcquireSpec spec;
  bool emulated = false;
  sim::StickConfig config;  // the emulator's configuration (when emulated)
  bool complete = false;    // closed cleanly, no damage
  // What was left out or found and is not an error (README "Bad
  // recordings"): one line each, naming the file; into results.json
  // "warnings" and on stderr.
  std::vector<std::string> warnings;
};

// Errors: not a recording, not a study recording (no plan in its header),
// a damaged plan; and, one line naming the file and the sample, a sensor's
// time stamps out of order or repeated (record::TimeOrderCheck), a value
// that is not finite without the chip's overflow flag, an axis constant over
// the whole recording (a stuck chip: every experiment moves the board or
// holds it long enough for the noise to show). An overflowed sample (NaN
// axis, flagged) is left out and counted in `warnings`, as is damage. A cut
// recording loads with complete = false. The file is streamed
// (record::RecordingReader::scan): only `samples` stays in memory.
Result<Loaded> load_recording(const std::string& path);

// True when `path` is a complete recording of `experiment` (resume skips it).
bool recording_complete(const std::string& path, const std::string& experiment);

}  // namespace imulab::study
