#include "session.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <sstream>

#include "bus/linux_i2c_dev.hpp"
#include "iio/auto_bus.hpp"
#include "commands.hpp"
#include "core/text_file.hpp"
#include "core/units.hpp"
#include "estimation/angles.hpp"
#include "fusion/registry.hpp"
#include "record/codec.hpp"
#include "replay/replay.hpp"
#include "runtime/acquisition.hpp"
#include "sim/wmm/wmm.hpp"

namespace imulab::app {
namespace {

constexpr const char* kDefaultAdapter = "/dev/i2c-1";  // Raspberry Pi header pins 3 (SDA) and 5 (SCL)

// --wmm's default year: now, from the system clock (sim::parse_wmm_site reads
// no clock).
double decimal_year_now() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  const int year = utc.tm_year + 1900;
  const bool leap = (year % 4 == 0 && year % 100 != 0) || year % 400 == 0;
  return year + (utc.tm_yday + (utc.tm_hour + utc.tm_min / 60.0) / 24.0) / (leap ? 366.0 : 365.0);
}

Result<double> wmm_site_declination(const std::string& text) {
  IMULAB_TRY_ASSIGN(const sim::WmmSite site, sim::parse_wmm_site(text));
  auto d = estimation::wmm_declination_deg(site.latitude_deg, site.longitude_deg, site.height_m / 1000.0,
                                           site.decimal_year.value_or(decimal_year_now()));
  if (!d) return make_error(ErrorKind::InvalidArgument, "--wmm '" + text + "': " + d.error().to_string());
  return d;
}

// Accepts one of `choices` written in any base CLI11 reads (0x1D, 29) and
// shows them in hex, as datasheets write addresses.
CLI::Validator address_choice(std::vector<int> choices) {
  std::string names;
  for (int c : choices) {
    char b[8];
    std::snprintf(b, sizeof b, "0x%02X", c);
    names += (names.empty() ? "" : "|") + std::string(b);
  }
  return CLI::Validator(
      [choices, names](std::string& text) -> std::string {
        int value = 0;
        if (!CLI::detail::lexical_cast(text, value) ||
            std::find(choices.begin(), choices.end(), value) == choices.end())
          return "'" + text + "' is not one of " + names;
        return {};
      },
      names);
}

}  // namespace

void add_sim_options(CLI::App& cmd, BusOptions& o) {
  const char* group = "Emulated sensor stick";
  cmd.add_option("--sim-config", o.sim_config_path, "Emulator configuration file (TOML; see README)")
      ->group(group)
      ->type_name("FILE")
      ->check(CLI::ExistingFile);
  cmd.add_option("--seed", o.seed, "Seed of every random stream of the emulator (default 1)")->group(group);
  cmd.add_option("--attitude", o.attitude,
                 "Board attitude ROLL,PITCH,HEADING in degrees (roll: right side down +, pitch: x up +, "
                 "heading of x from true north, clockwise)")
      ->group(group)
      ->type_name("R,P,H");
  cmd.add_option("--mag", o.magnetometer,
                 "Magnetometer fitted: hmc5883l (genuine, 0x1E), qmc5883l (GY-85 clone, 0x0D) or none")
      ->group(group)
      ->check(CLI::IsMember({"hmc5883l", "qmc5883l", "none"}));
  cmd.add_flag("--no-accel", o.no_accel, "Leave the ADXL345 off the emulated bus")->group(group);
  cmd.add_flag("--no-gyro", o.no_gyro, "Leave the ITG-3200 off the emulated bus")->group(group);
  cmd.add_option("--accel-address", o.accel_address, "ADXL345 address: 0x53 (default, ALT ADDRESS low) or 0x1D")
      ->group(group)
      ->check(address_choice({0x53, 0x1D}));
  cmd.add_option("--gyro-address", o.gyro_address, "ITG-3200 address: 0x68 (default, AD0 low) or 0x69")
      ->group(group)
      ->check(address_choice({0x68, 0x69}));
  cmd.add_flag("--ideal", o.ideal, "Perfect emulated sensors: no bias, scale error, noise or iron")->group(group);
}

void add_driver_options(CLI::App& cmd, DriverOptions& o) {
  cmd.add_option("--accel-offsets", o.accel_offsets,
                 "ADXL345 offset registers OFSX,OFSY,OFSZ in LSB of 15.6 mg, -128..127 (default: the thesis's "
                 "-3,-3,-5, right only for its chip; 0,0,0 for none)")
      ->group("Chips")
      ->type_name("X,Y,Z");
}

Result<devices::StickConfig> stick_driver_config(const DriverOptions& o) {
  devices::StickConfig c;
  if (!o.accel_offsets.empty()) {
    IMULAB_TRY_ASSIGN(c.accel.offsets, devices::adxl345::parse_offsets(o.accel_offsets));
  }
  return c;
}

void add_bus_options(CLI::App& cmd, BusOptions& o) {
  cmd.add_option("--bus", o.bus,
                 "I2C adapter: /dev/i2c-N, 'auto' (the first /dev/i2c-N where the probe finds the stick), "
                 "'iio' (the kernel's own drivers: read, angles, record, run), or 'sim' for the emulated sensor stick. "
                 "Default: /dev/i2c-1 when it exists, else sim");
  cmd.add_option("--iio-sysfs", o.iio_sysfs_root, "--bus iio: the IIO devices' sysfs directory")
      ->group("Linux hardware")
      ->capture_default_str();
  cmd.add_option("--iio-dev", o.iio_dev_root, "--bus iio: where the iio:deviceN nodes are")
      ->group("Linux hardware")
      ->capture_default_str();
  cmd.add_option("--auto-adapters", o.auto_adapters, "--bus auto: the adapters to try, in order (default /dev/i2c-0..31)")
      ->group("Linux hardware")
      ->delimiter(',');
  cmd.add_option("--turn", o.turn,
                 "Emulated board turns about its own x, y or z axis at DPS °/s from START_S s (a turntable; "
                 "default: still), e.g. z,40,12")
      ->group("Emulated sensor stick")
      ->type_name("AXIS,DPS[,START_S]");
  cmd.add_option("--trace", o.trace_path, "Append every I2C transfer to FILE (time s, messages, bytes, outcome)")
      ->type_name("FILE");
  add_sim_options(cmd, o);
}

Result<sim::StickConfig> stick_config_from(const BusOptions& o) {
  sim::StickConfig c;
  if (!o.sim_config_path.empty()) {
    IMULAB_TRY_ASSIGN(c, sim::load_stick_config(o.sim_config_path));
  }
  if (o.seed) c.seed = *o.seed;
  if (!o.attitude.empty()) {
    IMULAB_TRY_ASSIGN(const sim::Attitude a, sim::parse_attitude(o.attitude));
    c.roll_deg = a.roll_deg;
    c.pitch_deg = a.pitch_deg;
    c.yaw_deg = a.heading_deg;
  }
  if (!o.magnetometer.empty()) {
    IMULAB_TRY_ASSIGN(auto part, sim::parse_magnetometer_choice(o.magnetometer));
    c.mag_present = part.has_value();
    if (part) c.magnetometer = *part;
  }
  if (o.no_accel) c.accel_present = false;
  if (o.no_gyro) c.gyro_present = false;
  if (o.accel_address) c.accel_address = static_cast<uint16_t>(*o.accel_address);
  if (o.gyro_address) c.gyro_address = static_cast<uint16_t>(*o.gyro_address);
  if (o.ideal) c.errors.ideal = true;
  return c;
}

Result<std::unique_ptr<Session>> Session::open(const BusOptions& o) {
  auto s = std::unique_ptr<Session>(new Session());
  std::string which = o.bus;
  bool automatic = false;
  if (which.empty()) {
    automatic = true;
    which = bus::i2c_device_exists(kDefaultAdapter) ? kDefaultAdapter : "sim";
  }
  if (which == "sim") {
    IMULAB_TRY_ASSIGN(auto config, stick_config_from(o));
    if (o.realtime)
      s->clock_ = std::make_unique<MonotonicClock>(MonotonicClock::since_now());
    else
      s->clock_ = std::make_unique<VirtualClock>();
    s->stick_ = std::make_unique<sim::EmulatedStick>(config, *s->clock_);
    s->bus_ = &s->stick_->bus();
    std::ostringstream d;
    d << "the emulated sensor stick (" << (o.realtime ? "real" : "virtual") << " time, seed " << config.seed << ")";
    if (!o.turn.empty()) {
      IMULAB_TRY_ASSIGN(const sim::Turn turn, sim::parse_turn(o.turn));
      s->stick_->physics().set_motion(std::make_shared<sim::ConstantRotation>(
          sim::attitude_from_euler_deg(config.roll_deg, config.pitch_deg, config.yaw_deg), turn.board_axis,
          units::deg_to_rad(turn.rate_dps), from_seconds(turn.start_s)));
      s->turn_ = o.turn;
      d << ", turning about board " << turn.axis << " at " << turn.rate_dps << " °/s from " << turn.start_s << " s";
    }
    if (automatic) d << ": no " << kDefaultAdapter << " here";
    s->description_ = d.str();
  } else if (which == "iio") {
    // The kernel's drivers own the chips: there is no I2C bus to hand out.
    return make_error(ErrorKind::InvalidArgument,
                      "--bus iio (the kernel's IIO drivers) is read by `imulab read`, `angles`, `record` and `run`; this "
                      "command talks I2C to the chips: give --bus /dev/i2c-N or auto (and unbind the kernel drivers)");
  } else if (which == "auto") {
    const auto adapters = o.auto_adapters.empty() ? iio::default_adapters() : o.auto_adapters;
    IMULAB_TRY_ASSIGN(iio::AutoBus found,
                      iio::find_stick_bus(adapters, [](const std::string& name) -> Result<std::unique_ptr<bus::I2cBus>> {
                        IMULAB_TRY_ASSIGN(auto dev, bus::LinuxI2cDev::open(name));
                        return std::unique_ptr<bus::I2cBus>(std::move(dev));
                      }));
    s->hardware_ = std::move(found.bus);
    s->clock_ = std::make_unique<MonotonicClock>();
    s->bus_ = s->hardware_.get();
    s->description_ = s->hardware_->name() + " (--bus auto: " + found.tried.back() + ")";
  } else {
    if (which.rfind("/dev/", 0) != 0)
      return make_error(ErrorKind::InvalidArgument, "--bus '" + which + "' must be /dev/i2c-N or sim (or auto, iio)");
    IMULAB_TRY_ASSIGN(s->hardware_, bus::LinuxI2cDev::open(which));
    s->clock_ = std::make_unique<MonotonicClock>();
    s->bus_ = s->hardware_.get();
    s->description_ = which + (automatic ? " (found; --bus sim for the emulator)" : "");
  }
  if (!o.trace_path.empty()) {
    s->trace_file_ = std::make_unique<std::ofstream>(o.trace_path, std::ios::app);
    if (!*s->trace_file_) {
      Error e = make_error(ErrorKind::Io, "cannot open the trace file", errno);
      e.device = o.trace_path;
      return e;
    }
    std::ofstream* out = s->trace_file_.get();
    s->trace_ = std::make_unique<bus::TraceBus>(*s->bus_, *s->clock_, [out](const bus::TraceEntry& e) {
      *out << to_seconds(e.t) << " " << bus::format_trace(e) << "\n";
    });
    s->bus_ = s->trace_.get();
  }
  std::fprintf(stderr, "imulab: bus: %s\n", s->description_.c_str());
  return s;
}

void add_processing_options(CLI::App& cmd, ProcessingOptions& o) {
  const char* group = "Processing";
  cmd.add_option("--method", o.method, "thesis | product")
      ->check(CLI::IsMember({"thesis", "product"}))
      ->capture_default_str()
      ->group(group);
  cmd.add_option("--tilt-formula", o.tilt_formula, "Thesis tilt formula: two-axis | three-axis")
      ->check(CLI::IsMember({"two-axis", "three-axis"}))
      ->capture_default_str()
      ->group(group);
  cmd.add_option("--range", o.range, "Angle range: 360 (0..360) or 180 (-180..180)")
      ->check(CLI::IsMember({180, 360}))
      ->capture_default_str()
      ->group(group);
  cmd.add_option("--quantise", o.quantise_deg, "Thesis tilt steps in degrees: 0 (off), 5 or 10")
      ->check(CLI::IsMember({0.0, 5.0, 10.0}))
      ->capture_default_str()
      ->group(group);
  cmd.add_option("--alpha", o.alpha, "Low-pass weight of the new accelerometer sample, (0, 1]")
      ->check(CLI::Range(1e-6, 1.0))
      ->capture_default_str()
      ->group(group);
  auto* declination = cmd.add_option("--declination", o.declination_deg,
                                     "Magnetic declination, degrees east positive (Teruel 2016: -0.233)")
                           ->group(group);
  cmd.add_option("--wmm", o.wmm_site,
                 "Declination from WMM2025 at LAT,LON (degrees, WGS84; [-90, 90], [-180, 360]), HEIGHT_M above the "
                 "ellipsoid ([-1000, 850000], default 0) and decimal YEAR (2025.0-2030.0, default now), "
                 "e.g. 40.41,-1.11,915,2026.0")
      ->type_name("LAT,LON[,HEIGHT_M[,YEAR]]")
      ->check(CLI::Validator(
          [](std::string& text) -> std::string {
            auto d = wmm_site_declination(text);
            return d ? std::string() : d.error().message;
          },
          "LAT,LON[,HEIGHT_M[,YEAR]]"))
      ->excludes(declination)
      ->group(group);
  cmd.add_flag("--gyro-rounding", o.gyro_rounding, "Round the integrated gyro angle each sample (thesis; harmful)")
      ->group(group);
  cmd.add_option("--calibration", o.calibration_path,
                 "Calibration file (imulab calibrate --out): its accel, mag (hard/soft iron) and gyro sections "
                 "are applied to every sample")
      ->type_name("FILE")
      ->check(CLI::ExistingFile)
      ->group(group);
  std::string filters;
  for (const auto& f : fusion::filter_infos()) filters += "\n  " + f.name + ": " + f.summary;
  cmd.add_option("--fusion", o.fusion_filter,
                 "Also fuse the three sensors into an orientation (board -> ENU, shown in --json as \"fused\") "
                 "with this filter, clocked by the gyroscope:" + filters)
      ->type_name("FILTER")
      ->check(CLI::IsMember(fusion::filter_names()))
      ->group(group);
  cmd.add_option("--fusion-params", o.fusion_params_path,
                 "TOML of filter parameters, one table per filter (as imulab eval broad --params)")
      ->type_name("FILE")
      ->check(CLI::ExistingFile)
      ->needs("--fusion")
      ->group(group);
}

void add_display_option(CLI::App& cmd, double& seconds, const char* description) {
  cmd.add_option("--display", seconds, std::string(description) + " (0: a line per sample)")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
}

Result<LoadedCalibration> load_calibration_option(const std::string& path) {
  LoadedCalibration out;
  IMULAB_TRY_ASSIGN(out.toml, read_text_file(path, "the calibration file"));
  IMULAB_TRY_ASSIGN(out.file, calib::parse_calibration(out.toml, path));
  const auto* bytes = reinterpret_cast<const uint8_t*>(out.toml.data());
  char crc[16];
  std::snprintf(crc, sizeof crc, "%08x", record::codec::crc32({bytes, out.toml.size()}));
  out.id = std::filesystem::path(path).filename().string() + " created " + out.file.created + " crc32 " + crc;
  return out;
}

double resolve_declination(const ProcessingOptions& o, const sim::StickConfig* emulated, const char* command) {
  if (o.declination_deg) return *o.declination_deg;
  if (!o.wmm_site.empty()) {
    auto d = wmm_site_declination(o.wmm_site);  // checked when the command line was read
    if (d) {
      std::fprintf(stderr, "imulab %s: declination %+.4f° from WMM2025 at %s: true headings\n", command, *d,
                   o.wmm_site.c_str());
      return *d;
    }
    std::fprintf(stderr, "imulab %s: %s: headings are magnetic\n", command, d.error().to_string().c_str());
    return 0.0;
  }
  if (emulated != nullptr) {
    const sim::Site& site = emulated->site;
    // The same model and inputs as the emulator's own field (src/sim/physics.cpp).
    auto d = estimation::wmm_declination_deg(site.latitude_deg, site.longitude_deg, site.height_m / 1000.0,
                                             site.decimal_year);
    if (d) {
      std::fprintf(stderr, "imulab %s: declination %+.2f° from WMM2025 at the emulated site: true headings\n",
                   command, *d);
      return *d;
    }
    std::fprintf(stderr, "imulab %s: %s: headings are magnetic\n", command, d.error().to_string().c_str());
    return 0.0;
  }
  std::fprintf(stderr, "imulab %s: no --declination: headings are magnetic\n", command);
  return 0.0;
}

Result<double> gyro_sample_period_s(const record::Header& h) {
  IMULAB_TRY_ASSIGN(const runtime::AcquisitionConfig loop, replay::recorded_loop(h));
  if (loop.schedule == runtime::Schedule::EveryCycle) return to_seconds(loop.base_period);
  const record::ChipInfo* gyro = h.chip(record::SensorId::Gyro);
  // No gyroscope (or no rate recorded): the period is never used; keep it valid.
  return gyro != nullptr && gyro->output_rate_hz > 0.0 ? 1.0 / gyro->output_rate_hz : to_seconds(loop.base_period);
}

Result<processing::Processor> make_processor(const ProcessingOptions& o, double gyro_period_s,
                                             double declination_deg, calib::CalibrationFile calibration) {
  processing::Options p;
  p.method = o.method == "thesis" ? processing::Method::Thesis : processing::Method::Product;
  p.tilt_formula = o.tilt_formula == "two-axis" ? estimation::ThesisTiltFormula::TwoAxis
                                                : estimation::ThesisTiltFormula::ThreeAxis;
  p.range = o.range == 360 ? estimation::AngleRange::ZeroTo360 : estimation::AngleRange::PlusMinus180;
  p.quantise_step_deg = o.quantise_deg;
  p.alpha = o.alpha;
  p.gyro_rounding = o.gyro_rounding ? estimation::GyroRounding::ThesisNearestDegree : estimation::GyroRounding::None;
  p.declination_deg = declination_deg;
  p.gyro_period_s = gyro_period_s;
  p.calibration = std::move(calibration);
  p.fusion_filter = o.fusion_filter;
  if (!o.fusion_params_path.empty()) {
    IMULAB_TRY_ASSIGN(const fusion::FilterParams params, fusion::load_filter_params(o.fusion_params_path));
    // A file without the chosen filter's table would run it on its defaults
    // while the user believes it tuned: refused, naming what the file has.
    const auto it = params.find(o.fusion_filter);
    if (it == params.end()) {
      std::string tables;
      for (const auto& [name, values] : params) tables += (tables.empty() ? "[" : ", [") + name + "]";
      return make_error(ErrorKind::InvalidArgument, "--fusion-params " + o.fusion_params_path + ": no [" +
                                                        o.fusion_filter + "] table for --fusion " + o.fusion_filter +
                                                        " (the file has " + (tables.empty() ? "none" : tables) + ")");
    }
    p.fusion_params = it->second;
  }
  return processing::Processor::create(std::move(p));
}

ProcessedLines::ProcessedLines(processing::Processor processor, processing::LineFormat format, Nanos every,
                               std::FILE* out, std::string command)
    : processor_(std::move(processor)), format_(format), schedule_(every), out_(out), command_(std::move(command)) {
  std::fputs(processing::line_header(format_, processor_.options().method).c_str(), out_);
}

void ProcessedLines::feed(const devices::SensorSample& sample) {
  if (auto st = processor_.feed(sample); !st)
    std::fprintf(stderr, "imulab %s: %s\n", command_.c_str(), st.error().to_string().c_str());
  if (schedule_.due(sample.sample.t))
    std::fputs(processing::format_line(format_, processor_.estimate(), processor_.options().method).c_str(), out_);
}

Result<iio::IioStick> open_iio_stick(const BusOptions& options, const char* command, const char* mode) {
  const iio::Paths paths{options.iio_sysfs_root, options.iio_dev_root};
  IMULAB_TRY_ASSIGN(iio::IioStick stick, iio::open_stick(paths));
  for (const auto& n : stick.notes) std::fprintf(stderr, "imulab %s: %s\n", command, n.c_str());
  std::string which;
  for (const auto& s : stick.sensors) which += (which.empty() ? "" : ", ") + s.name() + " at " + s.dir();
  std::fprintf(stderr, "imulab: bus: the kernel's IIO drivers under %s (%s; %s)\n", paths.sysfs_root.c_str(),
               which.c_str(), mode);
  return stick;
}

int report_failure(const char* command, const Error& error) {
  std::fprintf(stderr, "imulab %s: %s\n", command, error.to_string().c_str());
  const bool usage = error.kind == ErrorKind::InvalidArgument || error.kind == ErrorKind::Parse;
  return usage ? kExitUsage : kExitDeviceError;
}

}  // namespace imulab::app
