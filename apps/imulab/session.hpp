// Which bus a command talks to, and everything that keeps it alive: the
// Linux adapter or the emulated stick, the clock that goes with it (real
// or virtual), and an optional trace.
#pragma once

#include <CLI/CLI.hpp>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "bus/i2c_bus.hpp"
#include "bus/trace_bus.hpp"
#include "calib/calibration_file.hpp"
#include "core/result.hpp"
#include "core/time.hpp"
#include "devices/stick/sensor_stick.hpp"
#include "iio/iio.hpp"
#include "processing/output.hpp"
#include "processing/processor.hpp"
#include "record/recording.hpp"
#include "sim/stick.hpp"

namespace imulab::app {

struct BusOptions {
  std::string bus;  // "" = auto: /dev/i2c-1 if present, else sim
  std::string sim_config_path;
  std::optional<uint64_t> seed;
  std::string attitude;  // "roll,pitch,heading" in degrees
  std::string magnetometer;  // hmc5883l | qmc5883l | none
  bool no_accel = false;
  bool no_gyro = false;
  std::optional<int> accel_address;
  std::optional<int> gyro_address;
  bool ideal = false;
  bool realtime = false;  // emulator paced by CLOCK_MONOTONIC instead of virtual time
  std::string turn;       // "AXIS,DPS[,START_S]": the emulated board turns (a turntable); "" = still
  std::string trace_path;
  // --bus iio: the kernel's IIO tree and device nodes (injectable for tests).
  std::string iio_sysfs_root = "/sys/bus/iio/devices";
  std::string iio_dev_root = "/dev";
  // --bus auto: the adapters tried, in order ("" = /dev/i2c-0 .. /dev/i2c-31).
  std::vector<std::string> auto_adapters;
};

// --bus iio: the IIO devices the kernel's drivers bound (iio::open_stick at
// the options' roots); says on stderr which, and how they are read (`mode`),
// and passes on the opening's notes.
Result<iio::IioStick> open_iio_stick(const BusOptions& options, const char* command, const char* mode);

// How the drivers configure the chips (defaults: the thesis's, SPEC §1).
struct DriverOptions {
  std::string accel_offsets;  // "X,Y,Z" in LSB of 15.6 mg; "" = the thesis's -3,-3,-5
};
void add_driver_options(CLI::App& cmd, DriverOptions& options);
Result<devices::StickConfig> stick_driver_config(const DriverOptions& options);

// Adds --bus, the emulator flags and --trace to a subcommand.
void add_bus_options(CLI::App& cmd, BusOptions& options);
// Only the emulator flags (for `emulate`, which has no --bus).
void add_sim_options(CLI::App& cmd, BusOptions& options);

// The emulator configuration the options describe (file, then flags).
Result<sim::StickConfig> stick_config_from(const BusOptions& options);

// How samples are processed (the thesis's or the product's angles, and a
// calibration file): the options of angles, run, record and replay.
struct ProcessingOptions {
  std::string method = "product";  // thesis | product
  std::string tilt_formula = "three-axis";
  int range = 180;
  double quantise_deg = 0.0;
  double alpha = estimation::LowPassParams{}.alpha;
  std::optional<double> declination_deg;
  std::string wmm_site;  // --wmm LAT,LON[,HEIGHT_M[,YEAR]]: the declination from WMM2025 there
  bool gyro_rounding = false;
  std::string calibration_path;  // "" = none
  std::string fusion_filter;     // "" = no fused orientation
  std::string fusion_params_path;
};
// --method, --tilt-formula, --range, --quantise, --alpha, --declination,
// --wmm, --gyro-rounding, --calibration, --fusion, --fusion-params.
void add_processing_options(CLI::App& cmd, ProcessingOptions& options);

// --display S: seconds of sample time between lines, 0 = a line per sample.
void add_display_option(CLI::App& cmd, double& seconds, const char* description);

// A calibration file as applied and as stored in a recording's header.
struct LoadedCalibration {
  calib::CalibrationFile file;
  std::string id;    // "NAME created DATE crc32 XXXXXXXX": which file, which version of it
  std::string toml;  // the file's text
};
Result<LoadedCalibration> load_calibration_option(const std::string& path);

// --declination, else WMM2025 at --wmm's site, else WMM2025 at the emulated
// site (when `emulated` is given), else 0 (magnetic headings); says which on
// stderr. --wmm is checked when the command line is read (a usage error).
double resolve_declination(const ProcessingOptions& options, const sim::StickConfig* emulated, const char* command);

// The time each gyroscope sample stands for: the loop's period when the
// recording's loop (replay::recorded_loop) read every chip each cycle (the
// thesis loop), else the chip's output period (see
// processing::Options::gyro_period_s). An unknown schedule or a bad period
// is an error naming it.
Result<double> gyro_sample_period_s(const record::Header& header);

// The Processor the options describe. Live loops and replay both take
// `gyro_period_s` from gyro_sample_period_s(header) (live: the header being
// recorded; replay: the one read back), so both build the same one.
Result<processing::Processor> make_processor(const ProcessingOptions& options, double gyro_period_s,
                                             double declination_deg, calib::CalibrationFile calibration);

// Feeds samples to a Processor and writes a line to `out` whenever the
// schedule says one is due; an error of a sample goes to stderr as
// "imulab COMMAND: ..." and the run goes on.
class ProcessedLines {
 public:
  // Writes the format's column header first.
  ProcessedLines(processing::Processor processor, processing::LineFormat format, Nanos every, std::FILE* out,
                 std::string command);
  void feed(const devices::SensorSample& sample);
  const processing::Processor& processor() const { return processor_; }

 private:
  processing::Processor processor_;
  processing::LineFormat format_;
  processing::LineSchedule schedule_;
  std::FILE* out_;
  std::string command_;
};

class Session {
 public:
  // Opens the bus the options name and says on stderr which one it is.
  static Result<std::unique_ptr<Session>> open(const BusOptions& options);
  bus::I2cBus& bus() { return *bus_; }
  Clock& clock() { return *clock_; }
  bool emulated() const { return stick_ != nullptr; }
  sim::EmulatedStick* stick() { return stick_.get(); }
  const std::string& description() const { return description_; }
  // --turn as given ("" when the emulated board is still, or on hardware).
  const std::string& turn() const { return turn_; }

 private:
  std::unique_ptr<Clock> clock_;
  std::unique_ptr<sim::EmulatedStick> stick_;
  std::unique_ptr<bus::I2cBus> hardware_;
  std::unique_ptr<std::ofstream> trace_file_;
  std::unique_ptr<bus::TraceBus> trace_;
  bus::I2cBus* bus_ = nullptr;
  std::string description_;
  std::string turn_;
};

}  // namespace imulab::app
