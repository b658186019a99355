// imulab read: N samples of all three chips, in SI units, with their times.
// The thesis's loop: every period (0.1 s) read what each chip has.
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "core/units.hpp"
#include "devices/stick/sensor_stick.hpp"
#include "iio/iio.hpp"
#include "runtime/stop_signal.hpp"
#include "session.hpp"

namespace imulab::app {
namespace {

struct ReadOptions {
  BusOptions bus;
  DriverOptions drivers;
  long count = 10;
  double period_s = 0.1;
  bool json = false;
  bool iio_buffered = false;
};

nlohmann::json flags_json(uint32_t f) {
  nlohmann::json out = nlohmann::json::array();
  if (f & devices::kSaturatedX) out.push_back("saturated_x");
  if (f & devices::kSaturatedY) out.push_back("saturated_y");
  if (f & devices::kSaturatedZ) out.push_back("saturated_z");
  if (f & devices::kOverflow) out.push_back("overflow");
  if (f & devices::kFromFifo) out.push_back("fifo");
  return out;
}

nlohmann::json vec_json(const Vec3& v) { return {v.x(), v.y(), v.z()}; }

nlohmann::json sample_json(const devices::VectorSample& s, bool fresh, Nanos t0, const char* unit_key) {
  return {{"t_s", to_seconds(s.t - t0)},
          {"fresh", fresh},
          {"raw", {s.raw[0], s.raw[1], s.raw[2]}},
          {unit_key, vec_json(s.value)},
          {"flags", flags_json(s.flags)}};
}

nlohmann::json reading_json(long index, Nanos t, Nanos t0, const devices::StickReading& r) {
  nlohmann::json j{{"index", index}, {"t_s", to_seconds(t - t0)}};
  if (r.accel.sample) j["accel"] = sample_json(*r.accel.sample, r.accel.fresh, t0, "mps2");
  if (r.mag.sample) j["mag"] = sample_json(*r.mag.sample, r.mag.fresh, t0, "uT");
  if (r.gyro.sample) {
    const auto& g = *r.gyro.sample;
    nlohmann::json gj = sample_json(g.gyro, r.gyro.fresh, t0, "rad_s");
    gj["dps"] = vec_json(g.rate_dps);
    gj["temperature_c"] = g.temperature_c;
    j["gyro"] = gj;
  }
  return j;
}

void print_header() {
  std::printf("%8s | %8s %8s %8s m/s² | %8s %8s %8s µT | %9s %9s %9s °/s | %6s\n", "t_s", "ax", "ay", "az", "mx",
              "my", "mz", "gx", "gy", "gz", "T_°C");
}

void print_row(Nanos t, Nanos t0, const devices::StickReading& r) {
  std::printf("%8.3f |", to_seconds(t - t0));
  const auto triple = [](const std::optional<devices::VectorSample>& s, double scale, const char* fmt, bool fresh) {
    for (int i = 0; i < 3; ++i) {
      if (s) std::printf(fmt, s->value[i] * scale);
      else std::printf(" %8s", "-");
    }
    std::printf(fresh || !s ? " " : "*");
  };
  triple(r.accel.sample, 1.0, " %8.4f", r.accel.fresh);
  std::printf("     |");
  triple(r.mag.sample, 1.0, " %8.3f", r.mag.fresh);
  std::printf("   |");
  std::optional<devices::VectorSample> g;
  if (r.gyro.sample) g = r.gyro.sample->gyro;
  triple(g, units::kDegPerRad, " %9.4f", r.gyro.fresh);
  std::printf("    |");
  if (r.gyro.sample) std::printf(" %6.2f\n", r.gyro.sample->temperature_c);
  else std::printf(" %6s\n", "-");
}

// --bus iio: the kernel's drivers own the chips; the same lines from the
// IIO sysfs files (one-shot) or the buffered scans (--iio-buffered), stamped
// on CLOCK_MONOTONIC like the i2c drivers' samples.
int run_read_iio(const ReadOptions& o) {
  auto stick = open_iio_stick(o.bus, "read", o.iio_buffered ? "buffered" : "one-shot sysfs reads");
  if (!stick) return report_failure("read", stick.error());
  MonotonicClock clock;
  // The kernel stamps scans on CLOCK_MONOTONIC once start_buffer asks for
  // it, the clock's own epoch 0: no offset.
  if (o.iio_buffered)
    for (auto& s : stick->sensors)
      if (auto st = s.start_buffer(128); !st) return report_failure("read", st.error());
  auto signals = runtime::ScopedStopSignals::install();
  if (!signals) return report_failure("read", signals.error());
  if (!o.json) print_header();
  devices::StickReading r;
  const auto put = [&r](const devices::SensorSample& x) {
    switch (x.sensor) {
      case devices::SensorId::Accel: r.accel = {x.sample, true}; break;
      case devices::SensorId::Mag: r.mag = {x.sample, true}; break;
      case devices::SensorId::Gyro: {
        devices::itg3200::GyroSample g;
        g.gyro = x.sample;
        g.rate_dps = x.sample.value * units::kDegPerRad;
        g.temperature_c = x.temperature_c.value_or(std::nan(""));
        r.gyro = {g, true};
        break;
      }
    }
  };
  const Nanos period = from_seconds(o.period_s);
  const Nanos t0 = clock.now();
  uint64_t errors_seen = 0;
  for (long i = 0; i < o.count && !runtime::stop_requested(); ++i) {
    clock.sleep_until(t0 + period * i);
    r.accel.fresh = r.mag.fresh = r.gyro.fresh = false;
    for (auto& s : stick->sensors) {
      std::vector<devices::SensorSample> got;
      Status st;
      if (o.iio_buffered) {
        st = s.read_buffered(clock, got);
      } else {
        auto one = s.read_oneshot(clock);
        if (one) got.push_back(std::move(one).value());
        else st = std::move(one.error());
      }
      if (!st) {
        std::fprintf(stderr, "imulab read: %s\n", st.error().to_string().c_str());
        ++errors_seen;
      }
      for (const auto& x : got) put(x);
    }
    const Nanos t = clock.now();
    if (o.json) std::cout << reading_json(i, t, t0, r).dump() << "\n";
    else print_row(t, t0, r);
    std::fflush(stdout);
  }
  if (o.iio_buffered)
    for (auto& s : stick->sensors) (void)s.stop_buffer();
  if (errors_seen > 0) {
    std::fprintf(stderr, "imulab read: %llu IIO read errors during the run\n",
                 static_cast<unsigned long long>(errors_seen));
    return kExitDeviceError;
  }
  return kExitOk;
}

int run_read(const ReadOptions& o) {
  if (o.bus.bus == "iio") return run_read_iio(o);
  auto drivers = stick_driver_config(o.drivers);
  if (!drivers) return report_failure("read", drivers.error());
  auto session = Session::open(o.bus);
  if (!session) return report_failure("read", session.error());
  Session& s = **session;
  const devices::ProbeReport probe = devices::probe_sensor_stick(s.bus());
  std::vector<std::string> notes;
  auto stick = devices::SensorStick::open(s.bus(), s.clock(), probe, *drivers, notes);
  for (const auto& n : notes) std::fprintf(stderr, "imulab read: %s\n", n.c_str());
  if (!stick) return report_failure("read", stick.error());
  devices::SensorStick& st = **stick;
  if (auto w = st.wait_for_first_samples(Nanos(2'000'000'000)); !w) return report_failure("read", w.error());

  // Ctrl-C / SIGTERM end the loop after the current line; the summary still prints.
  auto signals = runtime::ScopedStopSignals::install();
  if (!signals) return report_failure("read", signals.error());
  if (!o.json) {
    print_header();
    std::printf("(* = no new sample from that chip in this period: the previous one is shown)\n");
  }
  const Nanos period = from_seconds(o.period_s);
  const Nanos t0 = s.clock().now();
  uint64_t errors_seen = 0;
  long printed = 0;
  for (long i = 0; i < o.count && !runtime::stop_requested(); ++i) {
    s.clock().sleep_until(t0 + period * i);
    std::vector<Error> errors;
    const Nanos t = s.clock().now();
    const devices::StickReading r = st.poll(errors);
    for (const auto& e : errors) std::fprintf(stderr, "imulab read: %s\n", e.to_string().c_str());
    errors_seen += errors.size();
    if (o.json) std::cout << reading_json(i, t, t0, r).dump() << "\n";
    else print_row(t, t0, r);
    std::fflush(stdout);
    ++printed;
  }
  if (runtime::stop_requested()) std::fprintf(stderr, "imulab read: stopped by signal after %ld samples\n", printed);
  // The counters travel with each chip's latest sample.
  const devices::StickReading& last = st.latest();
  const auto summary = [](const char* part, const devices::DeviceCounters& c) {
    std::fprintf(stderr,
                 "imulab read: %s: %llu samples, %llu not ready, %llu bus errors, %llu saturated, "
                 "%llu reconfigurations\n",
                 part, static_cast<unsigned long long>(c.samples), static_cast<unsigned long long>(c.not_ready),
                 static_cast<unsigned long long>(c.bus_errors), static_cast<unsigned long long>(c.saturated),
                 static_cast<unsigned long long>(c.reconfigurations));
  };
  if (last.accel.sample) summary("ADXL345", last.accel.sample->counters);
  if (last.mag.sample) summary(st.mag_part().c_str(), last.mag.sample->counters);
  if (last.gyro.sample) summary("ITG-3200", last.gyro.sample->gyro.counters);
  if (errors_seen > 0) {
    std::fprintf(stderr, "imulab read: %llu bus/device errors during the run\n",
                 static_cast<unsigned long long>(errors_seen));
    return kExitDeviceError;
  }
  return kExitOk;
}

}  // namespace

void add_read_command(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("read", "Print samples of the three chips in SI units");
  cmd->footer(
      "Print COUNT samples of the three chips, one line every PERIOD seconds, in SI units:\n"
      "acceleration m/s² (specific force, +g up at rest), magnetic field µT, rate °/s (rad/s in JSON),\n"
      "gyro die temperature °C; chip axes. Chips run the thesis's configuration (SPEC §1): ADXL345 ±2 g\n"
      "10-bit 100 Hz with its offset registers at -3, -3, -5 LSB (15.6 mg/LSB), HMC5883L ±0.88 Ga 3 Hz\n"
      "continuous, ITG-3200 ±2000 °/s 5 Hz low-pass 125 Hz.\n"
      "A chip with no new sample in a period repeats its previous one (marked *, JSON \"fresh\": false).");
  auto o = std::make_shared<ReadOptions>();
  add_bus_options(*cmd, o->bus);
  add_driver_options(*cmd, o->drivers);
  cmd->add_option("-n,--count", o->count, "Number of samples to print")->check(CLI::Range(1L, 1'000'000'000L))
      ->capture_default_str();
  cmd->add_option("--period", o->period_s, "Seconds between samples (the thesis used 0.1)")
      ->check(CLI::Range(0.001, 3600.0))
      ->capture_default_str();
  cmd->add_flag("--json", o->json, "One JSON object per line (times in s from the first sample)");
  cmd->add_flag("--iio-buffered", o->iio_buffered,
                "--bus iio: read the buffered scans of /dev/iio:deviceN instead of the sysfs _raw files")
      ->group("Linux hardware");
  cmd->callback([o, &exit_code] { exit_code = run_read(*o); });
}

}  // namespace imulab::app
