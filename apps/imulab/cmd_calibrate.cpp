// imulab calibrate accel|mag|gyro|all: the accelerometer's bias, scale and
// cross-axis from static poses (and its mounting rotation when the poses'
// attitudes are known), the magnetometer's hard and soft iron from a turn,
// the gyroscope's bias and its temperature model from a rest. Live (the
// emulator's virtual rig, or the guided procedure: cmd_calibrate_live.cpp),
// or --from a recording or a CSV.
// Conventions (src/calib/README.md): calibrated = M · (raw − bias) for the
// accelerometer, calibrated = soft_iron · (raw − hard_iron) for the
// magnetometer, corrected = rate − bias(T) for the gyroscope.
#include <cstdio>
#include <fmt/format.h>
#include <iostream>
#include <nlohmann/json.hpp>

#include "calib/calibration_file.hpp"
#include "calib/csv_import.hpp"
#include "calib/recording_import.hpp"
#include "cmd_calibrate.hpp"
#include "commands.hpp"
#include "core/units.hpp"
#include "runtime/stop_signal.hpp"

namespace imulab::app {
namespace {

using calibrate::AccelInput;
using calibrate::GyroInput;
using calibrate::MagInput;
using calibrate::Options;

nlohmann::json vec(const Vec3& v) { return {v.x(), v.y(), v.z()}; }
nlohmann::json mat(const Mat3& m) {
  return {{m(0, 0), m(0, 1), m(0, 2)}, {m(1, 0), m(1, 1), m(1, 2)}, {m(2, 0), m(2, 1), m(2, 2)}};
}
nlohmann::json vec_list(const std::vector<Vec3>& vs) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& v : vs) out.push_back(vec(v));
  return out;
}

Error usage(const std::string& message) { return make_error(ErrorKind::InvalidArgument, message); }

// ---- inputs from a file ----

// Loads the CSV, checks its magnitudes against `unit`, and says how many
// saturated rows (at `full_scale`, the import's rule) were left out.
Result<calib::CsvData> load_checked_csv(const std::string& path, const calib::CsvImportOptions& c,
                                        const std::string& unit, const char* full_scale) {
  IMULAB_TRY_ASSIGN(auto data, calib::load_xyz_csv(path, c));
  IMULAB_TRY(calib::check_magnitudes(data, path, unit));
  if (data.saturated_rows > 0)
    std::fprintf(stderr, "imulab calibrate: %s: %zu saturated row(s) (%s, first on line %zu) left out of the fit\n",
                 path.c_str(), data.saturated_rows, full_scale, data.first_saturated_line);
  return data;
}

Result<calib::CsvData> load_csv(const Options& o, bool magnetic) {
  calib::CsvImportOptions c;
  if (o.format != "csv") {
    // SisFall: the column map, unit, rate and terminator are the format's
    // (calib/csv_import.hpp); only its accelerometers are a calibration's input.
    if (magnetic) return usage("--format " + o.format + ": SisFall has no magnetometer (accel only)");
    if (!o.unit.empty() || !o.columns.empty() || !o.time_column.empty() || o.rate_hz || o.gain != 0.0)
      return usage("--format " + o.format + " sets the columns, unit, gain and rate: leave out --unit, --gain, "
                   "--columns, --time-column and --rate");
    c = calib::sisfall_options(o.format == "sisfall" ? calib::SisFallSensor::Adxl345 : calib::SisFallSensor::Mma8451q);
    return load_checked_csv(o.from, c, "counts-per-g (" + o.format + ")", "an axis at the chip's full scale");
  }
  if (o.unit.empty())
    return usage("--from a CSV needs --unit (uT, gauss, counts-per-gauss, g, mps2, counts-per-g)");
  IMULAB_TRY_ASSIGN(c.unit, calib::parse_csv_unit(o.unit));
  if (calib::is_magnetic(c.unit) != magnetic)
    return usage("--unit " + o.unit + " is not a unit of the " + (magnetic ? "magnetometer" : "accelerometer"));
  c.gain = o.gain;
  if (!o.columns.empty()) {
    IMULAB_TRY_ASSIGN(c.columns, calib::parse_csv_columns(o.columns));
  }
  if (!o.time_column.empty()) c.time_column = o.time_column;
  c.sample_rate_hz = o.rate_hz;
  return load_checked_csv(o.from, c, o.unit, "an axis at the end of the count range");
}

// A CSV names no chip: say so rather than guess one.
const char* kCsvChip = "unknown (CSV import)";

Result<AccelInput> file_accel(const Options& o, const calib::RecordingInputs* rec) {
  AccelInput in;
  if (rec != nullptr) {
    if (rec->accel_saturated > 0)
      std::fprintf(stderr, "imulab calibrate: %s: %zu saturated accelerometer sample(s) left out of the fit\n",
                   o.from.c_str(), rec->accel_saturated);
    if (rec->accel.empty()) return usage(o.from + ": the recording holds no accelerometer samples");
    in.samples = rec->accel;
    in.chip_id = rec->accel_chip_id;
    if (rec->gravity_mps2) in.gravity_mps2 = *rec->gravity_mps2;
    return in;
  }
  IMULAB_TRY_ASSIGN(auto csv, load_csv(o, false));
  if (csv.t_s.empty())
    return usage("--from " + o.from + ": rest detection needs a time column (--time-column NAME) or the sample rate (--rate HZ)");
  for (size_t i = 0; i < csv.xyz.size(); ++i) in.samples.push_back({csv.t_s[i], csv.xyz[i]});
  in.chip_id = kCsvChip;
  return in;
}

Result<MagInput> file_mag(const Options& o, const calib::RecordingInputs* rec) {
  MagInput in;
  in.fit.expected_field_uT = o.expected_field_uT;
  if (rec != nullptr) {
    if (rec->mag_uT.empty()) return usage(o.from + ": the recording holds no magnetometer samples");
    in.samples_uT = rec->mag_uT;
    in.chip_id = rec->mag_chip_id;
    if (!in.fit.expected_field_uT) in.fit.expected_field_uT = rec->field_uT;
    in.fit.expected_horizontal_uT = rec->horizontal_field_uT;
    return in;
  }
  IMULAB_TRY_ASSIGN(auto csv, load_csv(o, true));
  in.samples_uT = csv.xyz;
  in.chip_id = kCsvChip;
  return in;
}

Result<GyroInput> file_gyro(const Options& o, const calib::RecordingInputs* rec) {
  if (rec == nullptr)
    return usage("calibrate gyro --from needs a recording (imulab record): a CSV has no die temperature");
  if (rec->gyro_saturated > 0)
    std::fprintf(stderr, "imulab calibrate: %s: %zu saturated gyroscope sample(s) left out of the fit\n",
                 o.from.c_str(), rec->gyro_saturated);
  if (rec->gyro.empty())
    return usage(o.from + ": the recording holds no gyroscope samples with a die temperature");
  GyroInput in;
  in.samples = rec->gyro;
  in.chip_id = rec->gyro_chip_id;
  in.fit.refuse_motion = false;  // a recording moves between its poses: its rests are used
  return in;
}

// ---- the fits ----

std::string bits(uint8_t b) {
  std::string out = "0b";
  for (int k = 7; k >= 0; --k) out += (b >> k) & 1 ? '1' : '0';
  return out;
}

// The bias applied in the chip instead (SPEC §4.4): OFSX..OFSZ, 15.6 mg/LSB,
// two's complement, added by the ADXL345 to every reading (data sheet Rev. G
// p. 24, "Offset Calibration"). What the registers cannot hold (their
// quantisation, saturation) is left over, and scale and cross-axis still
// need the file: with the registers written, the file's bias must not be
// applied as well.
Result<nlohmann::json> offset_registers_json(const Vec3& bias_mps2) {
  IMULAB_TRY_ASSIGN(const auto r, calib::adxl345_offset_registers(bias_mps2 / units::kStandardGravity_mps2));
  nlohmann::json bytes = nlohmann::json::array();
  for (uint8_t b : r.byte) bytes.push_back(bits(b));
  return nlohmann::json{{"registers", r.value},
                        {"register_bytes", bytes},
                        {"saturated", r.saturated},
                        {"remaining_bias_mps2", vec(r.remaining_bias_g * units::kStandardGravity_mps2)},
                        {"option", fmt::format("--accel-offsets {},{},{}", r.value[0], r.value[1], r.value[2])}};
}

Result<nlohmann::json> thesis_accel(const AccelInput& in) {
  // Thesis Table 3: rows = measured axis, columns = X+ X− Y+ Y− Z+ Z−, in g.
  calib::SixPositionTable table;
  for (int c = 0; c < 6; ++c) table.col(c) = in.poses[static_cast<size_t>(c)].mean_mps2 / units::kStandardGravity_mps2;
  const auto t = calib::thesis_six_position_offsets(table);
  const auto up_down = calib::six_pose_bias_scale(table);
  nlohmann::json bytes = nlohmann::json::array();
  for (uint8_t b : t.register_byte) bytes.push_back(bits(b));
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (int c = 0; c < 6; ++c) row.push_back(table(r, c));
    rows.push_back(row);
  }
  return nlohmann::json{{"sensor", "accel"},
                        {"method", "thesis-six-position"},
                        {"table_g", rows},
                        {"columns", {"X+", "X-", "Y+", "Y-", "Z+", "Z-"}},
                        {"offset_g", vec(t.offset_g)},
                        {"offset_mg", t.offset_mg},
                        {"offset_lsb", t.offset_lsb},
                        {"ofs_registers", t.register_value},
                        {"ofs_register_bytes", bytes},
                        {"up_down_bias_g", vec(up_down.bias_g)},
                        {"up_down_scale", vec(up_down.scale)}};
}

Result<nlohmann::json> fit_accel(const Options& o, AccelInput in, calib::CalibrationFile& file) {
  if (o.method == "thesis") return thesis_accel(in);
  if (o.method == "reference") {
    IMULAB_TRY_ASSIGN(const auto cal, calib::fit_accel_reference(in.poses));
    file.accel = calib::to_section(cal, in.chip_id);
    IMULAB_TRY_ASSIGN(auto registers, offset_registers_json(cal.bias_mps2));
    return nlohmann::json{
        {"sensor", "accel"},
        {"method", "least-squares-12"},
        {"convention",
         "calibrated = A^-1 * (raw - bias) in the BOARD frame, A = sensitivity = diag(scale) (I + K) R(mounting)^T; m/s²"},
        {"bias", vec(cal.bias_mps2)},
        {"bias_sigma", vec(cal.bias_sigma_mps2)},
        {"sensitivity", mat(cal.sensitivity)},
        {"sensitivity_sigma", mat(cal.sensitivity_sigma)},
        {"scale", vec(cal.parts.scale)},
        {"scale_sigma", vec(cal.parts_sigma.scale)},
        {"misalignment", vec(cal.parts.misalignment_rad)},
        {"misalignment_sigma", vec(cal.parts_sigma.misalignment_rad)},
        {"mounting_rotation_rad", vec(cal.parts.mounting_rotation_rad)},
        {"mounting_rotation_sigma_rad", vec(cal.parts_sigma.mounting_rotation_rad)},
        {"gravity_mps2", cal.gravity_mps2},
        {"adxl345_offsets", registers},
        {"quality",
         {{"poses", cal.poses},
          {"residual_rms_mps2", cal.magnitude_residual_rms_mps2},
          {"residual_max_mps2", cal.magnitude_residual_max_mps2},
          {"vector_residual_rms_mps2", cal.residual_rms_mps2},
          {"raw_residual_rms_mps2", cal.raw_residual_rms_mps2}}}};
  }
  std::vector<Vec3> means;
  if (in.poses.empty()) {
    IMULAB_TRY_ASSIGN(const auto found, calib::detect_static_poses(in.samples, {}));
    for (const auto& p : found.poses) means.push_back(p.mean_mps2);
  } else {
    for (const auto& p : in.poses) means.push_back(p.mean_mps2);
  }
  calib::AccelFitOptions fit;
  fit.gravity_mps2 = in.gravity_mps2;
  IMULAB_TRY_ASSIGN(const auto cal, calib::fit_accel_calibration(means, fit));
  file.accel = calib::to_section(cal, in.chip_id);
  IMULAB_TRY_ASSIGN(auto registers, offset_registers_json(cal.bias_mps2));
  return nlohmann::json{
      {"sensor", "accel"},
      {"method", "least-squares-9"},
      {"convention", "calibrated = M * (raw - bias), M = (diag(scale) (I + K))^-1, K from misalignment; m/s²"},
      {"bias", vec(cal.bias_mps2)},
      {"bias_sigma", vec(cal.bias_sigma_mps2)},
      {"scale", vec(cal.scale)},
      {"scale_sigma", vec(cal.scale_sigma)},
      {"misalignment", vec(cal.misalignment_rad)},
      {"misalignment_sigma", vec(cal.misalignment_sigma_rad)},
      {"gravity_mps2", cal.gravity_mps2},
      {"adxl345_offsets", registers},
      {"quality",
       {{"poses", cal.poses},
        {"residual_rms_mps2", cal.residual_rms_mps2},
        {"residual_max_mps2", cal.residual_max_mps2},
        {"raw_residual_rms_mps2", cal.raw_residual_rms_mps2}}}};
}

Result<nlohmann::json> fit_mag(const Options& o, const MagInput& in, calib::CalibrationFile& file) {
  if (o.method == "thesis") {
    IMULAB_TRY_ASSIGN(const auto t, calib::thesis_min_max(in.samples_uT));
    return nlohmann::json{{"sensor", "mag"},         {"method", "thesis-min-max"}, {"samples", in.samples_uT.size()},
                          {"alpha_uT", t.alpha},     {"beta_uT", t.beta},          {"sigma", t.sigma}};
  }
  IMULAB_TRY_ASSIGN(const auto cal, calib::calibrate_magnetometer(in.samples_uT, in.fit));
  file.mag = calib::to_section(cal, in.chip_id);
  const auto& q = cal.quality;
  return nlohmann::json{
      {"sensor", "mag"},
      {"method", calib::to_string(cal.method)},
      {"convention", "calibrated = soft_iron * (raw - hard_iron), µT"},
      {"hard_iron", vec(cal.hard_iron_uT)},
      {"hard_iron_sigma", vec(cal.hard_iron_sigma_uT)},
      {"soft_iron", mat(cal.soft_iron)},
      {"soft_iron_sigma", mat(cal.soft_iron_sigma)},
      {"radius_uT", cal.radius_uT},
      {"note", cal.note},
      {"quality",
       {{"samples", q.samples},
        {"residual_rms_uT", q.residual_rms_uT},
        {"residual_percent", q.residual_percent},
        {"field_uT", q.raw_field_uT},
        {"expected_field_uT", q.expected_field_uT ? nlohmann::json(*q.expected_field_uT) : nlohmann::json(nullptr)},
        {"coverage", q.coverage},
        {"raw_spread", q.raw_spread},
        {"calibrated_spread", q.calibrated_spread},
        {"heading_error_deg", q.heading_error_deg}}}};
}

Result<nlohmann::json> fit_gyro(const GyroInput& in, calib::CalibrationFile& file) {
  IMULAB_TRY_ASSIGN(const auto cal, calib::calibrate_gyro(in.samples, in.fit));
  file.gyro = calib::to_section(cal, in.chip_id);
  return nlohmann::json{
      {"sensor", "gyro"},
      {"method", cal.method},
      {"convention",
       "corrected = rate - bias(T), bias(T) = bias + sum_k temperature_coefficients[k-1] (T - "
       "reference_temperature_c)^k; rad/s, °C"},
      {"reference_temperature_c", cal.reference_temperature_c},
      {"bias", vec(cal.bias_rad_s)},
      {"bias_sigma", vec(cal.bias_sigma_rad_s)},
      {"bias_dps", vec(cal.bias_rad_s * units::kDegPerRad)},
      {"temperature_coefficients", vec_list(cal.temperature_coefficients)},
      {"temperature_coefficients_sigma", vec_list(cal.temperature_coefficients_sigma)},
      {"quality",
       {{"samples", cal.samples},
        {"duration_s", cal.duration_s},
        {"rest_s", cal.rest_s},
        {"still_fraction", cal.still_fraction},
        {"temperature_min_c", cal.min_temperature_c},
        {"temperature_max_c", cal.max_temperature_c},
        {"residual_rms", vec(cal.residual_rms_rad_s)},
        {"window_noise", vec(cal.window_noise_rad_s)}}}};
}

// ---- the command ----

Status check_options(const Options& o, bool recording) {
  if (o.sensor == "all" && !recording)
    return usage("calibrate all needs --from a recording (imulab record); live, calibrate one sensor at a time");
  if (o.method == "reference" && o.sensor != "accel")
    return usage("--method reference is the accelerometer's 12-parameter fit with known attitudes");
  if (o.method == "reference" && !o.from.empty())
    return usage("--method reference needs the poses' attitudes: the emulator's virtual rig, or --guided on a fixture; "
                 "a file does not carry them");
  if (o.method == "thesis" && o.sensor == "gyro")
    return usage("the thesis's gyro bias is the mean of its first 200 samples (imulab angles --method thesis); "
                 "calibrate gyro has the rest and temperature model only");
  if (o.method == "thesis" && o.sensor == "accel" && !o.from.empty())
    return usage("--method thesis for the accelerometer needs the six labelled positions: live only");
  if (o.method == "thesis" && o.sensor == "all") return usage("--method thesis: one sensor at a time");
  return {};
}

// The exit status for an error: live, a refused fit is a failed check (1),
// from a file it is bad input (2); a stop by the operator is 1.
int fail(const Error& e, bool live) {
  if (calibrate::is_stopped(e)) {
    std::fprintf(stderr, "imulab calibrate: %s\n", e.message.c_str());
    return kExitCheckFailed;
  }
  const int rc = report_failure("calibrate", e);
  return live && rc == kExitUsage ? kExitCheckFailed : rc;
}

int run_calibrate(const Options& o) {
  const bool recording = !o.from.empty() && calib::is_recording_file(o.from);
  if (auto st = check_options(o, recording); !st) return report_failure("calibrate", st.error());
  std::optional<calib::RecordingInputs> rec;
  if (recording) {
    auto loaded = calib::load_recording_inputs(o.from);
    if (!loaded) return report_failure("calibrate", loaded.error());
    rec = std::move(loaded).value();
    if (!rec->recovery.empty()) std::fprintf(stderr, "imulab calibrate: %s", rec->recovery.c_str());
  }
  std::unique_ptr<Session> session;
  std::optional<runtime::ScopedStopSignals> signals;
  const bool live = o.from.empty();
  if (live) {
    auto opened = Session::open(o.bus);
    if (!opened) return report_failure("calibrate", opened.error());
    session = std::move(opened).value();
    if (o.sim_shake > 0 && !session->emulated())
      return report_failure("calibrate", usage("--sim-shake is the emulated operator's: only on the emulator"));
    // Ctrl-C ends a guided procedure cleanly (nothing written).
    runtime::clear_stop_request();
    auto installed = runtime::ScopedStopSignals::install();
    if (!installed) return report_failure("calibrate", installed.error());
    signals.emplace(std::move(installed).value());
  }
  Options effective = o;
  effective.guided = live && (o.guided || !session->emulated());

  calib::CalibrationFile file;
  file.created = calib::iso8601_now_utc();
  nlohmann::json out;
  const std::vector<std::string> sensors =
      o.sensor == "all" ? std::vector<std::string>{"accel", "mag", "gyro"} : std::vector<std::string>{o.sensor};
  for (const std::string& sensor : sensors) {
    Result<nlohmann::json> result = usage("no sensor");
    if (sensor == "accel") {
      auto in = live ? calibrate::live_accel(*session, effective) : file_accel(o, rec ? &*rec : nullptr);
      result = in ? fit_accel(effective, std::move(in).value(), file) : Result<nlohmann::json>(in.error());
    } else if (sensor == "mag") {
      auto in = live ? calibrate::live_mag(*session, effective) : file_mag(o, rec ? &*rec : nullptr);
      result = in ? fit_mag(effective, *in, file) : Result<nlohmann::json>(in.error());
    } else {
      auto in = live ? calibrate::live_gyro(*session, effective) : file_gyro(o, rec ? &*rec : nullptr);
      result = in ? fit_gyro(*in, file) : Result<nlohmann::json>(in.error());
    }
    if (!result) {
      // A refused fit of a file names the file (the fits know only samples).
      Error e = std::move(result).error();
      if (!live && e.device.empty() && e.message.find(o.from) == std::string::npos) e.device = o.from;
      return fail(e, live);
    }
    if (sensors.size() == 1) {
      out = std::move(result).value();
    } else {
      out[sensor] = std::move(result).value();
    }
  }
  if (!o.out.empty()) {
    if (!file.accel && !file.mag && !file.gyro)
      return report_failure("calibrate", usage("--out: the thesis's methods have no file form"));
    if (auto st = calib::save_calibration(o.out, file); !st) return report_failure("calibrate", st.error());
    std::fprintf(stderr, "imulab calibrate: wrote %s\n", o.out.c_str());
  }
  std::cout << (o.json ? out.dump() : out.dump(2)) << "\n";
  return kExitOk;
}

}  // namespace

void add_calibrate_command(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand(
      "calibrate", "Calibrate the accelerometer (static poses), magnetometer (a turn) or gyroscope (a rest)");
  cmd->footer(
      "accel: bias, scale and cross-axis (9 parameters, each with its standard uncertainty) from at least 10\n"
      "       static poses found by rest detection; residual |a| - g. --method reference: the 12-parameter\n"
      "       linear fit raw = A f + bias when each pose's attitude is known (the virtual rig, or a fixture):\n"
      "       A holds the chip's mounting rotation too, and the result is in the board frame. --method thesis:\n"
      "       the six positions and Table 4's offsets (OFSX..OFSZ bytes). The fits also give adxl345_offsets:\n"
      "       the OFSX..OFSZ values (15.6 mg/LSB) that remove the bias in the chip, to apply with\n"
      "       --accel-offsets X,Y,Z (run, angles, record) instead of the file's bias, not as well.\n"
      "mag:   ellipsoid fit (algebraic start, geometric refinement): hard iron and soft iron, residual, field\n"
      "       strength against the WMM, sphere coverage, implied heading error; a level (2-D) turn is detected\n"
      "       and fitted as an ellipse; --method thesis: the thesis's min/max alpha, beta, sigma.\n"
      "gyro:  bias at rest (stillness and convergence tested) and, when the die temperature spans 1 °C or more\n"
      "       (the warm-up after power-on), a polynomial of the bias in temperature; refused when the board moves.\n"
      "Live: on the emulated stick the virtual rig moves the board itself; on hardware (or with --guided) the\n"
      "guided procedure says on stderr which pose to hold or how to turn, and the operator answers with Enter;\n"
      "a bad pose is asked again; Ctrl-C stops it, saying what was collected, and nothing is written.\n"
      "--from FILE: a recording (imulab record; `all` calibrates its three sensors into one file) or a CSV\n"
      "of x, y, z (header row, or --columns) with --unit uT|gauss|counts-per-gauss|g|mps2|counts-per-g [--gain];\n"
      "accel needs times: a t/t_s/time column, --time-column NAME, or --rate HZ. --format sisfall reads the\n"
      "SisFall dataset's files (nine integers a line ending in ';', CRLF, no header, 200 Hz): its ADXL345,\n"
      "columns 1-3 at 1/256 g per count (13 bits over ±16 g), or with sisfall-mma8451q its MMA8451Q, columns\n"
      "7-9 at 1/1024 g (14 bits over ±8 g); columns 4-6 are its ITG3200. Rows at a chip's full scale (or at\n"
      "±32767 counts in any counts CSV) are left out of the fit and counted on stderr. A CSV whose median\n"
      "magnitude does not fit the declared unit (0.3-3 g, 5-500 µT) is refused, naming the likely unit.\n"
      "--json: one object in one convention (src/calib/README.md, `calibrate --json`): mag calibrated =\n"
      "soft_iron * (raw - hard_iron); accel calibrated = M * (raw - bias), M = (diag(scale) (I + K))^-1; each\n"
      "value with its *_sigma (standard uncertainty) and the quality figures.\n"
      "--out FILE writes the calibration file (TOML, src/calib/README.md). Exit status: 0 done; 1 a live fit\n"
      "refused (the board moved, too few poses) or the operator stopped; 2 bad usage or input; 3 a bus error.");
  auto o = std::make_shared<Options>();
  cmd->add_option("sensor", o->sensor, "accel | mag | gyro | all (all: --from a recording only)")
      ->required()
      ->check(CLI::IsMember({"accel", "mag", "gyro", "all"}));
  add_bus_options(*cmd, o->bus);
  cmd->add_option("--method", o->method, "best | thesis | reference (accel with known attitudes)")
      ->check(CLI::IsMember({"best", "thesis", "reference"}))
      ->capture_default_str();
  cmd->add_flag("--guided", o->guided, "The guided procedure (the default on hardware; on the emulator an emulated "
                                       "operator answers the prompts)");
  cmd->add_option("--duration", o->duration_s,
                  "Seconds: gyro, the hold (default 300); mag --guided, the longest turn (default 600)")
      ->check(CLI::Range(1.0, 86400.0));
  cmd->add_option("--from", o->from, "A recording (imulab record) or a CSV of x, y, z recorded elsewhere")
      ->check(CLI::ExistingFile)
      ->group("Input");
  cmd->add_option("--format", o->format,
                  "csv | sisfall (the SisFall dataset's ADXL345, columns 1-3, 1/256 g per count, 200 Hz) | "
                  "sisfall-mma8451q (its columns 7-9, 1/1024 g per count)")
      ->check(CLI::IsMember({"csv", "sisfall", "sisfall-mma8451q"}))
      ->capture_default_str()
      ->group("Input");
  cmd->add_option("--unit", o->unit, "Unit of the CSV values")->group("Input");
  cmd->add_option("--gain", o->gain, "LSB per gauss or per g, for counts units")->group("Input");
  cmd->add_option("--columns", o->columns, "X,Y,Z column numbers (1-based) instead of header names")->group("Input");
  cmd->add_option("--time-column", o->time_column, "Name of the time column (s)")->group("Input");
  cmd->add_option("--rate", o->rate_hz, "Sample rate in Hz of a CSV without a time column (row k at k/rate s)")
      ->check(CLI::PositiveNumber)
      ->group("Input");
  cmd->add_option("--expected-field", o->expected_field_uT, "Local field magnitude in µT (WMM) for the check");
  cmd->add_option("--sim-shake", o->sim_shake,
                  "Emulator: the operator (--guided) or the rig (gyro) shakes the board during pose N, the first "
                  "time (to see a pose refused and asked again)")
      ->check(CLI::Range(1, 100))
      ->group("Emulated sensor stick");
  cmd->add_option("--out", o->out, "Write the calibration file (TOML)")->type_name("FILE");
  cmd->add_flag("--json", o->json, "One-line JSON");
  cmd->callback([o, &exit_code] { exit_code = run_calibrate(*o); });
}

}  // namespace imulab::app
