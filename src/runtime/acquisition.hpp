// Multi-rate acquisition of the Sensor Stick, one call per cycle of the
// periodic executor (issue 3). Each sensor is read at its own output rate,
// when its ready bit (or the accelerometer's FIFO) says a sample is there;
// every sample is stamped at acquisition on the injected clock (the drivers
// do it: clock.now() after the transfer), FIFO entries back-dated one
// output period each (Adxl345::drain_fifo; the newest entry's anchor refined
// on the chip's output grid, see fifo_anchor), and pushed as a devices::SensorSample
// into the SPSC ring; the health counters travel inside each sample
// (VectorSample.counters).
//
// Two schedules of the same class:
//  - WhenDue (multi-rate): a fast base period (2.5 ms by default: the longest
//    single read, the magnetometer's ready poll + re-check + data at 100 kHz,
//    takes 2.0 ms of bus time, and the gyroscope's 8 ms must stay more than
//    two base periods). A sensor is
//    polled only from shortly before its next sample is due (one base period
//    early), so the ready-bit polls stay few: at the Pi's 100 kHz I2C one
//    register read is 0.39 ms of bus time, and polling all three chips every
//    cycle would fill the bus. The accelerometer is switched to FIFO stream
//    mode at initialise and drained when entries are present: a late cycle
//    loses nothing (32 entries = 320 ms at 100 Hz). A cycle serves the due
//    sensors in the order they fell due, and starts another sensor only if
//    its last measured cost fits in the cycle's budget (a fraction of the
//    base period), so I2C bursts are spread over cycles instead of
//    overrunning them. A configuration register is re-checked (one per call,
//    PX4-style, see devices/common/config_check.hpp) in cycles with time
//    left; the magnetometer's with each of its reads (see service_mag).
//  - EveryCycle (the thesis's configuration, SPEC §1): one loop at 0.1 s that
//    reads every sensor once per cycle when it has data (the magnetometer at
//    3 Hz has data every third or fourth cycle) and re-checks one
//    configuration register of each (the magnetometer's when it has data).
//
// The cycle allocates nothing, drivers and emulated bus included, except on
// an error (an Error carries its message): tests/runtime/test_no_alloc.cpp
// counts every operator new during 2 s of cycles on the emulated stick.
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "core/result.hpp"
#include "core/time.hpp"
#include "devices/adxl345/adxl345.hpp"
#include "devices/hmc5883l/hmc5883l.hpp"
#include "devices/itg3200/itg3200.hpp"
#include "devices/qmc5883l/qmc5883l.hpp"
#include "devices/sample.hpp"
#include "runtime/spsc_ring.hpp"

namespace imulab::runtime {

using devices::kSensorCount;
using devices::SensorId;
// What travels through the ring (and into a recording): devices::SensorSample.
using SampleRing = SpscRing<devices::SensorSample>;

// The drivers, initialised by the caller (SensorStick::open or by hand);
// any may be absent (nullptr), at most one magnetometer.
struct AcquisitionDevices {
  devices::adxl345::Adxl345* accel = nullptr;
  devices::itg3200::Itg3200* gyro = nullptr;
  devices::hmc5883l::Hmc5883l* hmc5883l = nullptr;
  devices::qmc5883l::Qmc5883l* qmc5883l = nullptr;
};

enum class Schedule { WhenDue, EveryCycle };

struct AcquisitionConfig {
  Schedule schedule = Schedule::WhenDue;
  // The executor's period (what cycle() is called at): the due-time margin
  // and the budget are measured in it.
  Nanos base_period{2'500'000};
  double budget_fraction = 0.9;   // WhenDue: a cycle starts another sensor only within this share of the period
  bool accel_stream_fifo = true;  // WhenDue: initialise() puts an ADXL345 that is in bypass into stream mode
  bool recheck_config = true;     // re-read one configuration register at a time
  // FIFO entries: refine the driver's "newest = now" stamp on the chip's
  // output-period grid (see Acquisition::fifo_anchor). false: keep the
  // driver's stamps as they are.
  bool accel_fifo_grid = true;

  // The thesis's loop: every sensor once per 0.1 s cycle, no FIFO.
  static AcquisitionConfig thesis() {
    AcquisitionConfig c;
    c.schedule = Schedule::EveryCycle;
    c.base_period = Nanos(100'000'000);
    c.accel_stream_fifo = false;
    return c;
  }
};

// The last error of a sensor, without its text (copying the text would
// allocate in the periodic path).
struct ErrorNote {
  ErrorKind kind = ErrorKind::Io;
  int errno_value = 0;
  std::optional<uint8_t> reg;
};

struct SensorCounters {
  uint64_t samples = 0;        // pushed into the ring
  uint64_t dropped = 0;        // refused by a full ring
  uint64_t polls = 0;          // ready-bit / FIFO-status reads
  uint64_t empty_polls = 0;    // ... that found nothing new
  uint64_t errors = 0;         // failed reads and re-checks (bus errors, config mismatches)
  uint64_t retries = 0;        // polls that followed a failed one: a failure is retried
                               // next cycle, never within the cycle (it would eat the budget)
  uint64_t saturated = 0;      // pushed samples with an axis at the end of its range
  uint64_t reconfigurations = 0;  // the driver's count (chip found reset, configured again)
                                  // as of its newest sample
  uint64_t config_checks = 0;  // configuration registers re-read
  // A poll found nothing more than kStallPeriods output periods after the
  // last sample: counted once per silence (a data-ready bit that is never
  // set, a chip reset into standby). Samples the chip made meanwhile are lost.
  uint64_t stalls = 0;
  // The raw counts came unchanged kStuckRepeats times in a row (frozen data
  // registers); counted once per run of repeats. Samples flagged saturated
  // or overflowed do not count: a clipped axis legitimately repeats.
  uint64_t stuck = 0;
  std::optional<ErrorNote> last_error;
};

// A live chip's noise changes at least one axis's counts from sample to
// sample; 16 identical in a row (0.16 s at 100 Hz, 5 s at 3 Hz) does not
// happen by chance at the emulated noise levels (the soak's fault-free
// stretches, tests/soak, count none in hours), but a frozen register does.
inline constexpr uint64_t kStuckRepeats = 16;
inline constexpr int64_t kStallPeriods = 3;

struct AcquisitionCounters {
  uint64_t cycles = 0;
  uint64_t deferred = 0;  // WhenDue: a due sensor left for the next cycle by the budget
  std::array<SensorCounters, kSensorCount> sensor{};
  const SensorCounters& operator[](SensorId s) const { return sensor[devices::sensor_index(s)]; }
};

class Acquisition {
 public:
  Acquisition(AcquisitionDevices devices, Clock& clock, SampleRing& ring, AcquisitionConfig config = {});

  // Checks the configuration against the chips' output periods, switches
  // the accelerometer to stream mode (WhenDue, accel_stream_fifo), and
  // schedules every sensor as due now. Bus errors come back as they are.
  Status initialise();
  // One base period's work. Call from the periodic task only.
  void cycle();
  // Collects what is still in the accelerometer's FIFO, so a stop loses none of it.
  void finalise();

  bool present(SensorId s) const { return state_[devices::sensor_index(s)].present; }
  // The chip's configured output period (0 when absent).
  Nanos output_period(SensorId s) const { return state_[devices::sensor_index(s)].period; }
  // Read on the periodic thread, or after the loop has stopped.
  const AcquisitionCounters& counters() const { return counters_; }

 private:
  struct State {
    bool present = false;
    Nanos period{0};
    Nanos next_due{0};
    Nanos last_cost{0};
    bool grid_valid = false;
    Nanos grid{0};             // when the chip made its last sample read (estimate)
    Nanos last_empty_poll{0};  // start of the last poll that found nothing
    bool retry_pending = false;  // the last poll or re-check failed
    bool has_sample = false;
    Nanos last_sample{0};      // when the last sample was read (acquisition time)
    bool stalled = false;      // counted in stalls, no sample since
    Nanos last_stall_check{0}; // last re-check of a stalled magnetometer
    std::array<int16_t, 3> last_raw{};
    uint64_t repeats = 0;      // samples in a row with last_raw
  };
  // Polls one sensor and pushes what it has; true when samples came.
  bool service(SensorId s);
  bool service_accel();
  bool service_gyro();
  bool service_mag();
  void recheck(SensorId s);
  void empty_poll(SensorId s);
  // Time of the newest of `n` FIFO entries whose status was read at `status_time`.
  Nanos fifo_anchor(Nanos status_time, size_t n, uint64_t overflows);
  void push(SensorId s, const devices::VectorSample& v, std::optional<double> temperature_c = std::nullopt);
  void note_error(SensorId s, const Error& e);
  // When the chip made the sample read at `read_time` (on its output grid).
  Nanos made_at(SensorId s, Nanos read_time);
  void schedule_after_sample(SensorId s, Nanos made);
  SensorCounters& c(SensorId s) { return counters_.sensor[devices::sensor_index(s)]; }

  AcquisitionDevices dev_;
  Clock& clock_;
  SampleRing& ring_;
  AcquisitionConfig config_;
  std::array<State, kSensorCount> state_{};
  std::array<uint64_t, kSensorCount> sequence_{};
  AcquisitionCounters counters_;
  size_t next_recheck_ = 0;
  Nanos poll_start_{0};         // when the current service() began
  bool fifo_grid_valid_ = false;
  Nanos fifo_last_{0};          // stamp of the newest FIFO entry pushed
  uint64_t fifo_overflows_ = 0; // the driver's overrun count at that drain
};

}  // namespace imulab::runtime
