// imulab angles: tilt, heading, rotated angle and gyro angles, live, by the
// thesis's method (SPEC §1: low-pass, atan tilt, level heading, first-200
// bias, optional rounding) or the product's (aerospace roll/pitch,
// tilt-compensated heading, bias at rest): the stick polled once a period,
// its latest samples through processing::Processor (the path run, record
// --angles-out and replay share).
#include <cstdio>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "devices/stick/sensor_stick.hpp"
#include "iio/iio.hpp"
#include "processing/output.hpp"
#include "processing/processor.hpp"
#include "runtime/stop_signal.hpp"
#include "session.hpp"

namespace imulab::app {
namespace {

struct AnglesOptions {
  BusOptions bus;
  DriverOptions drivers;
  long count = 20;
  double period_s = 0.1;
  ProcessingOptions processing;
  bool json = false;
};

void feed(processing::Processor& p, const devices::SensorSample& sample, std::vector<Error>& errors) {
  if (auto st = p.feed(sample); !st) errors.push_back(st.error());
}

void print_line(const processing::Processor& p, long index, double t_s, bool json) {
  if (json) {
    nlohmann::json j = processing::angles_json(p.estimate(), p.options().method);
    j["index"] = index;
    j["t_s"] = t_s;
    std::fputs((j.dump() + "\n").c_str(), stdout);
  } else {
    std::fputs(processing::angles_text_line(t_s, p.estimate()).c_str(), stdout);
  }
  std::fflush(stdout);
}

// --bus iio: the kernel's drivers own the chips; each period a one-shot
// sysfs read of each (src/iio), through the same processing.
int run_angles_iio(const AnglesOptions& o, calib::CalibrationFile calibration) {
  auto stick = open_iio_stick(o.bus, "angles", "one-shot sysfs reads");
  if (!stick) return report_failure("angles", stick.error());
  const double declination = resolve_declination(o.processing, nullptr, "angles");
  auto processor = make_processor(o.processing, o.period_s, declination, std::move(calibration));
  if (!processor) return report_failure("angles", processor.error());
  if (!o.json)
    std::fputs(processing::line_header(processing::LineFormat::Angles, processor->options().method).c_str(), stdout);
  auto signals = runtime::ScopedStopSignals::install();
  if (!signals) return report_failure("angles", signals.error());
  MonotonicClock clock;
  const Nanos period = from_seconds(o.period_s);
  const Nanos t0 = clock.now();
  int exit_code = kExitOk;
  for (long i = 0; i < o.count && !runtime::stop_requested(); ++i) {
    clock.sleep_until(t0 + period * i);
    std::vector<Error> errors;
    for (auto& sensor : stick->sensors) {
      auto sample = sensor.read_oneshot(clock);
      if (sample) feed(*processor, *sample, errors);
      else errors.push_back(sample.error());
    }
    for (const auto& e : errors) std::fprintf(stderr, "imulab angles: %s\n", e.to_string().c_str());
    if (!errors.empty()) exit_code = kExitDeviceError;
    print_line(*processor, i, static_cast<double>(i) * o.period_s, o.json);
  }
  return exit_code;
}

int run_angles(const AnglesOptions& o) {
  auto drivers = stick_driver_config(o.drivers);
  if (!drivers) return report_failure("angles", drivers.error());
  calib::CalibrationFile calibration;
  if (!o.processing.calibration_path.empty()) {
    auto loaded = load_calibration_option(o.processing.calibration_path);
    if (!loaded) return report_failure("angles", loaded.error());
    calibration = std::move(loaded->file);
  }
  if (o.bus.bus == "iio") return run_angles_iio(o, std::move(calibration));
  auto session = Session::open(o.bus);
  if (!session) return report_failure("angles", session.error());
  Session& s = **session;
  const double declination =
      resolve_declination(o.processing, s.stick() != nullptr ? &s.stick()->config() : nullptr, "angles");
  // One poll per PERIOD: every gyro sample fed stands for one period (SPEC §1).
  auto processor = make_processor(o.processing, o.period_s, declination, std::move(calibration));
  if (!processor) return report_failure("angles", processor.error());
  const devices::ProbeReport probe = devices::probe_sensor_stick(s.bus());
  std::vector<std::string> notes;
  auto stick = devices::SensorStick::open(s.bus(), s.clock(), probe, *drivers, notes);
  for (const auto& n : notes) std::fprintf(stderr, "imulab angles: %s\n", n.c_str());
  if (!stick) return report_failure("angles", stick.error());
  if (auto w = (*stick)->wait_for_first_samples(Nanos(2'000'000'000)); !w) return report_failure("angles", w.error());
  const processing::Method method = processor->options().method;
  if (!o.json) std::fputs(processing::line_header(processing::LineFormat::Angles, method).c_str(), stdout);
  // Ctrl-C / SIGTERM end the loop after the current line; the summary still prints.
  auto signals = runtime::ScopedStopSignals::install();
  if (!signals) return report_failure("angles", signals.error());
  const Nanos period = from_seconds(o.period_s);
  const Nanos t0 = s.clock().now();
  int exit_code = kExitOk;
  for (long i = 0; i < o.count && !runtime::stop_requested(); ++i) {
    s.clock().sleep_until(t0 + period * i);
    std::vector<Error> errors;
    const devices::StickReading r = (*stick)->poll(errors);
    // The latest sample of each chip, once per period, as the thesis's loop read them.
    if (r.accel.sample) feed(*processor, {devices::SensorId::Accel, *r.accel.sample}, errors);
    if (r.mag.sample) feed(*processor, {devices::SensorId::Mag, *r.mag.sample}, errors);
    if (r.gyro.sample) feed(*processor, {devices::SensorId::Gyro, r.gyro.sample->gyro, r.gyro.sample->temperature_c}, errors);
    for (const auto& e : errors) std::fprintf(stderr, "imulab angles: %s\n", e.to_string().c_str());
    if (!errors.empty()) exit_code = kExitDeviceError;
    print_line(*processor, i, static_cast<double>(i) * o.period_s, o.json);
  }
  return exit_code;
}

}  // namespace

void add_angles_command(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("angles", "Show tilt, heading, rotated angle and gyro angles live");
  cmd->footer(
      "Every PERIOD: the latest sample of each chip through the processing (src/processing), then\n"
      "accelerometer tilt, magnetometer heading and the angle turned since start, and the gyroscope's\n"
      "integrated angles, in degrees.\n"
      "  --method thesis   the 2016 thesis exactly (SPEC §1): low-pass α, the two- or three-axis atan\n"
      "                    tilt extended to a full turn, 0..360 or ±180, optional 5°/10° steps; level\n"
      "                    heading atan2(B_y, B_x); gyro bias = mean of the first 200 periods (hold the\n"
      "                    board still!), then angle += rate·period (--gyro-rounding: the thesis's\n"
      "                    rounding to whole degrees, which hides any rate below 0.5°/period).\n"
      "  --method product  aerospace roll (±180) and pitch (±90), tilt-compensated heading, gyro bias\n"
      "                    estimated whenever the board is at rest (default).\n"
      "Headings are true when a declination is known (--declination, or the emulated site's WMM2025\n"
      "value), magnetic otherwise. Hard- and soft-iron correction, accelerometer bias/scale and the gyro\n"
      "bias come only from --calibration FILE (made by imulab calibrate accel|mag|gyro --out FILE):\n"
      "without it the raw values are used. With a [gyro] section the product integrates from the first\n"
      "sample instead of waiting for rest. The same processing runs in imulab run and imulab replay.\n"
      "--bus iio reads the chips the kernel's drivers bound, one-shot through sysfs each PERIOD.");
  auto o = std::make_shared<AnglesOptions>();
  add_bus_options(*cmd, o->bus);
  add_driver_options(*cmd, o->drivers);
  cmd->add_option("-n,--count", o->count, "Number of lines")->check(CLI::Range(1L, 1'000'000'000L))->capture_default_str();
  cmd->add_option("--period", o->period_s, "Seconds between lines (the thesis used 0.1)")
      ->check(CLI::Range(0.001, 3600.0))
      ->capture_default_str();
  add_processing_options(*cmd, o->processing);
  cmd->add_flag("--json", o->json, "One JSON object per line");
  cmd->callback([o, &exit_code] { exit_code = run_angles(*o); });
}

}  // namespace imulab::app
