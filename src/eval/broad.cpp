#include "eval/broad.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "core/text_file.hpp"
#include "core/units.hpp"
#include "record/hdf5_handle.hpp"

namespace imulab::eval {
namespace {

using hdf5::Handle;

class TrialReader {
 public:
  explicit TrialReader(std::string path) : path_(std::move(path)) {}

  Error fail(const std::string& what) const {
    return make_error(ErrorKind::Parse, what).with_device(path_);
  }

  Status open() {
    file_ = H5Fopen(path_.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (file_ < 0) return make_error(ErrorKind::Io, "HDF5: cannot open the file as HDF5").with_device(path_);
    return {};
  }
  ~TrialReader() {
    if (file_ >= 0) H5Fclose(file_);
  }
  TrialReader(const TrialReader&) = delete;
  TrialReader& operator=(const TrialReader&) = delete;

  Result<double> sampling_rate_hz() const {
    if (H5Aexists(file_, "sampling_rate") <= 0) return fail("no root attribute sampling_rate");
    Handle attr(H5Aopen(file_, "sampling_rate", H5P_DEFAULT), H5Aclose);
    Handle space(H5Aget_space(attr.get()), H5Sclose);
    if (!attr.ok() || !space.ok()) return fail("attribute sampling_rate: cannot open it");
    if (H5Sget_simple_extent_npoints(space.get()) != 1) return fail("attribute sampling_rate: not a single value");
    double fs = 0.0;
    if (H5Aread(attr.get(), H5T_NATIVE_DOUBLE, &fs) < 0) return fail("attribute sampling_rate: not a number");
    if (!std::isfinite(fs) || fs <= 0.0) return fail("attribute sampling_rate: " + std::to_string(fs) + " is not a rate in Hz");
    return fs;
  }

  // The rows of a floating-point dataset of shape (rows, cols).
  Result<hsize_t> matrix_rows(const std::string& name, hsize_t cols) const {
    IMULAB_TRY_ASSIGN(Handle ds, open_dataset(name));
    Handle type(H5Dget_type(ds.get()), H5Tclose);
    if (H5Tget_class(type.get()) != H5T_FLOAT) return fail("dataset " + name + ": not floating point");
    IMULAB_TRY_ASSIGN(auto dims, shape(ds.get(), name));
    if (dims.size() != 2 || dims[1] != cols)
      return fail("dataset " + name + ": shape " + shape_text(dims) + ", expected (N," + std::to_string(cols) + ")");
    if (dims[0] > kMaxTrialRows)
      return fail("dataset " + name + ": " + std::to_string(dims[0]) + " rows, more than the " +
                  std::to_string(kMaxTrialRows) + " a trial may have");
    return dims[0];
  }

  // The whole dataset (its shape checked by matrix_rows) as doubles,
  // row-major, into `dst`: straight into the trial's vectors, no copy.
  Status read_matrix(const std::string& name, double* dst) const {
    IMULAB_TRY_ASSIGN(Handle ds, open_dataset(name));
    if (H5Dread(ds.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, dst) < 0)
      return fail("dataset " + name + ": read failed");
    return {};
  }

  // The movement flags, read with the dataset's own (native) integer or
  // enum type: BROAD stores an HDF5 enum over int8 {FALSE=0, TRUE=1}, and
  // HDF5 converts an enum to nothing else.
  // `rows`: imu_gyr's, checked before anything is read.
  Result<std::vector<uint8_t>> movement(hsize_t rows) const {
    const std::string name = "movement";
    IMULAB_TRY_ASSIGN(Handle ds, open_dataset(name));
    IMULAB_TRY_ASSIGN(auto dims, shape(ds.get(), name));
    if (dims.size() != 1 && !(dims.size() == 2 && dims[1] == 1))
      return fail("dataset movement: shape " + shape_text(dims) + ", expected (N,)");
    if (dims[0] != rows)
      return fail("dataset movement: " + std::to_string(dims[0]) + " rows, imu_gyr has " + std::to_string(rows));
    Handle file_type(H5Dget_type(ds.get()), H5Tclose);
    Handle native(H5Tget_native_type(file_type.get(), H5T_DIR_ASCEND), H5Tclose);
    const H5T_class_t cls = H5Tget_class(native.get());
    if (cls != H5T_ENUM && cls != H5T_INTEGER) return fail("dataset movement: neither an enum nor an integer type");
    const size_t size = H5Tget_size(native.get());
    if (size != 1 && size != 2 && size != 4 && size != 8)
      return fail("dataset movement: integer size " + std::to_string(size) + " bytes");
    int64_t false_value = 0, true_value = 1;
    if (cls == H5T_ENUM) {
      IMULAB_TRY_ASSIGN(false_value, enum_value(native.get(), "FALSE", size));
      IMULAB_TRY_ASSIGN(true_value, enum_value(native.get(), "TRUE", size));
    }
    Handle base(cls == H5T_ENUM ? H5Tget_super(native.get()) : H5Tcopy(native.get()), H5Tclose);
    const bool is_signed = H5Tget_sign(base.get()) == H5T_SGN_2;
    std::vector<unsigned char> raw(static_cast<size_t>(rows) * size);
    if (!raw.empty() && H5Dread(ds.get(), native.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, raw.data()) < 0)
      return fail("dataset movement: read failed");
    std::vector<uint8_t> out(static_cast<size_t>(rows));
    for (size_t i = 0; i < out.size(); ++i) {
      const int64_t v = decode(&raw[i * size], size, is_signed);
      if (v != false_value && v != true_value)
        return fail("dataset movement: row " + std::to_string(i) + " holds " + std::to_string(v) +
                    ", neither FALSE nor TRUE");
      out[i] = v == true_value ? 1 : 0;
    }
    return out;
  }

 private:
  Result<Handle> open_dataset(const std::string& name) const {
    if (H5Lexists(file_, name.c_str(), H5P_DEFAULT) <= 0) return fail("no dataset " + name);
    hid_t id = H5Dopen2(file_, name.c_str(), H5P_DEFAULT);
    if (id < 0) return fail(name + " is not a dataset");
    return Handle(id, H5Dclose);
  }

  Result<std::vector<hsize_t>> shape(hid_t ds, const std::string& name) const {
    Handle space(H5Dget_space(ds), H5Sclose);
    const int rank = space.ok() ? H5Sget_simple_extent_ndims(space.get()) : -1;
    if (rank < 1 || rank > 2) return fail("dataset " + name + ": rank " + std::to_string(rank) + ", expected 1 or 2");
    std::vector<hsize_t> dims(static_cast<size_t>(rank));
    H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
    return dims;
  }

  static std::string shape_text(const std::vector<hsize_t>& dims) {
    std::string s = "(";
    for (size_t i = 0; i < dims.size(); ++i) s += (i ? "," : "") + std::to_string(dims[i]);
    return s + ")";
  }

  Result<int64_t> enum_value(hid_t type, const char* member, size_t size) const {
    unsigned char buf[8] = {};
    if (H5Tenum_valueof(type, member, buf) < 0) return fail(std::string("dataset movement: the enum has no member ") + member);
    Handle base(H5Tget_super(type), H5Tclose);
    return decode(buf, size, H5Tget_sign(base.get()) == H5T_SGN_2);
  }

  static int64_t decode(const unsigned char* p, size_t size, bool is_signed) {
    switch (size) {
      case 1: { int8_t s; uint8_t u; std::memcpy(&s, p, 1); std::memcpy(&u, p, 1); return is_signed ? s : u; }
      case 2: { int16_t s; uint16_t u; std::memcpy(&s, p, 2); std::memcpy(&u, p, 2); return is_signed ? s : u; }
      case 4: { int32_t s; uint32_t u; std::memcpy(&s, p, 4); std::memcpy(&u, p, 4); return is_signed ? s : int64_t{u}; }
      default: { int64_t s; std::memcpy(&s, p, 8); return s; }
    }
  }

  std::string path_;
  hid_t file_ = -1;
};

// The vectors are read as flat arrays of doubles: Eigen's fixed-size types
// are their coefficients and nothing else.
static_assert(sizeof(Vec3) == 3 * sizeof(double) && sizeof(Quat) == 4 * sizeof(double));

bool has_nan(const Quat& q) { return !std::isfinite(q.w() + q.x() + q.y() + q.z()); }

std::string num(double v) {
  std::ostringstream o;
  o.precision(4);
  o << v;
  return o.str();
}

const char* axis_name(int c) { return c == 0 ? "x" : c == 1 ? "y" : c == 2 ? "z" : "w"; }

// The limits of what a BROAD-shaped trial may hold, and why.
// A sampling rate outside this is a period, a wrong unit or garbage
// (BROAD: 285.7 Hz; MEMS IMUs sample at 1 Hz to a few kHz).
constexpr double kMinRate_hz = 1.0, kMaxRate_hz = 100000.0;
// Seconds of data a filter starts from before the first scored row (the
// rest phase is its convergence time; BROAD's trials rest 26-48 s), and
// seconds of scored rows the metric needs to be a mean of something.
constexpr double kMinStartup_s = 1.0, kMinScored_s = 1.0;
// A row of opt_quat is a unit quaternion (BROAD's deviate by < 1e-15).
constexpr double kUnitTolerance = 1e-3;
// |ω| beyond 4000 °/s (the widest MEMS gyroscope range) read as rad/s is
// not a rate any such gyroscope measures: °/s written where rad/s belongs
// (BROAD's largest is 25 rad/s). Slow trials in °/s stay below this: the
// check is by magnitude, as the CSV import's unit check is.
constexpr double kMaxRate_rad_s = 4000.0 * units::kRadPerDeg;
// The median |a| of a trial (mostly gravity) and |m| (the Earth's field,
// 25-65 µT), as in calib/csv_import.cpp's check_magnitudes.
constexpr double kMinAcc_mps2 = 0.3 * units::kStandardGravity_mps2, kMaxAcc_mps2 = 3.0 * units::kStandardGravity_mps2;
constexpr double kMinMag_uT = 5.0, kMaxMag_uT = 500.0;
// Clipped: an axis held at its trial extreme for this many rows in a row,
// at a magnitude no smaller than the narrowest full-scale range of its
// kind (250 °/s, 2 g): a real signal's peak is not flat for 5 samples
// (BROAD's extremes are held 1-2 rows); a clipped sensor's is.
constexpr size_t kClipRun = 5;
constexpr double kMinFullScaleGyr_rad_s = 250.0 * units::kRadPerDeg, kMinFullScaleAcc_mps2 = 2.0 * units::kStandardGravity_mps2;

double median_norm(const std::vector<Vec3>& v) {
  std::vector<double> n(v.size());
  for (size_t i = 0; i < v.size(); ++i) n[i] = v[i].norm();
  const auto mid = n.begin() + static_cast<std::ptrdiff_t>(n.size() / 2);
  std::nth_element(n.begin(), mid, n.end());
  return *mid;
}

Status check_finite(const TrialReader& r, const std::string& name, const std::vector<Vec3>& v) {
  for (size_t i = 0; i < v.size(); ++i)
    for (int c = 0; c < 3; ++c)
      if (!std::isfinite(v[i][c]))
        return r.fail("dataset " + name + ": row " + std::to_string(i) + " column " + std::to_string(c) + " (" +
                      axis_name(c) + ") is " + (std::isnan(v[i][c]) ? "NaN" : "infinite"));
  return {};
}

// Dead axes and clipped runs of one IMU dataset; min_full_scale 0: no clip check.
Status check_axes(const TrialReader& r, const std::string& name, const std::vector<Vec3>& v, double min_full_scale) {
  for (int c = 0; c < 3; ++c) {
    double lo = v[0][c], hi = v[0][c];
    for (const auto& x : v) lo = std::min(lo, x[c]), hi = std::max(hi, x[c]);
    if (lo == hi)
      return r.fail("dataset " + name + ": column " + std::to_string(c) + " (" + axis_name(c) + ") holds " + num(lo) +
                    " in all " + std::to_string(v.size()) + " rows: a dead axis");
    if (min_full_scale <= 0.0) continue;
    for (const double extreme : {lo, hi}) {
      if (std::abs(extreme) < min_full_scale) continue;
      size_t run = 0;
      for (size_t i = 0; i < v.size(); ++i) {
        run = v[i][c] == extreme ? run + 1 : 0;
        if (run == kClipRun) {
          size_t end = i;
          while (end + 1 < v.size() && v[end + 1][c] == extreme) ++end;
          return r.fail("dataset " + name + ": rows " + std::to_string(i + 1 - kClipRun) + "-" + std::to_string(end) +
                        " of column " + std::to_string(c) + " (" + axis_name(c) + ") sit at its extreme " + num(extreme) +
                        ": clipped (saturated) samples, which a filter would take for the true value");
        }
      }
    }
  }
  return {};
}

// What load_broad_trial refuses beyond the shapes (issue 9: bad analysis
// inputs are errors, never NaN results). Lost tracking (opt_quat NaN in
// all four) is BROAD's own marking, not an error: the metric leaves those
// rows out and counts them.
Status check_trial(const TrialReader& r, const BroadTrial& t) {
  const double fs = t.sampling_rate_hz;
  if (fs < kMinRate_hz || fs > kMaxRate_hz)
    return r.fail("attribute sampling_rate: " + num(fs) + " Hz, outside " + num(kMinRate_hz) + "-" + num(kMaxRate_hz) +
                  " Hz (BROAD: 285.7): a period or a wrong unit?");
  if (t.size() < 2) return r.fail("dataset imu_gyr: " + std::to_string(t.size()) + " row(s): too short for any filter");
  IMULAB_TRY(check_finite(r, "imu_gyr", t.gyr_rad_s));
  IMULAB_TRY(check_finite(r, "imu_acc", t.acc_mps2));
  IMULAB_TRY(check_finite(r, "imu_mag", t.mag_uT));
  // Units before clipping: a full scale means nothing in the wrong unit.
  size_t fastest = 0;
  for (size_t i = 1; i < t.size(); ++i)
    if (t.gyr_rad_s[i].norm() > t.gyr_rad_s[fastest].norm()) fastest = i;
  if (t.gyr_rad_s[fastest].norm() > kMaxRate_rad_s)
    return r.fail("dataset imu_gyr: row " + std::to_string(fastest) + " turns at " + num(t.gyr_rad_s[fastest].norm()) +
                  " rad/s, beyond the 4000 °/s of any MEMS gyroscope: the values look like °/s (BROAD: rad/s)");
  const double acc = median_norm(t.acc_mps2);
  if (acc < kMinAcc_mps2 || acc > kMaxAcc_mps2) {
    const double g = units::kStandardGravity_mps2;
    std::string why = ": check the unit (BROAD: m/s²)";
    if (acc * g >= kMinAcc_mps2 && acc * g <= kMaxAcc_mps2) why = ": the values look like g (BROAD: m/s²)";
    return r.fail("dataset imu_acc: the median |acceleration| is " + num(acc) + " m/s², outside " + num(kMinAcc_mps2) +
                  "-" + num(kMaxAcc_mps2) + " (gravity is 9.81)" + why);
  }
  const double mag = median_norm(t.mag_uT);
  if (mag < kMinMag_uT || mag > kMaxMag_uT) {
    std::string why = ": check the unit (BROAD: µT)";
    if (mag * units::kMicroteslaPerGauss >= kMinMag_uT && mag * units::kMicroteslaPerGauss <= kMaxMag_uT)
      why = ": the values look like gauss (BROAD: µT)";
    else if (mag / 1000.0 >= kMinMag_uT && mag / 1000.0 <= kMaxMag_uT)
      why = ": the values look like nT (BROAD: µT)";
    return r.fail("dataset imu_mag: the median |field| is " + num(mag) + " µT, outside " + num(kMinMag_uT) + "-" +
                  num(kMaxMag_uT) + " (the Earth's is 25-65)" + why);
  }
  IMULAB_TRY(check_axes(r, "imu_gyr", t.gyr_rad_s, kMinFullScaleGyr_rad_s));
  IMULAB_TRY(check_axes(r, "imu_acc", t.acc_mps2, kMinFullScaleAcc_mps2));
  IMULAB_TRY(check_axes(r, "imu_mag", t.mag_uT, 0.0));  // its repeats are its slower update (BROAD: 3-5 rows), not clipping
  size_t first_moving = t.size(), scored = 0;
  for (size_t i = 0; i < t.size(); ++i) {
    const Quat& q = t.opt_quat[i];
    const int nans = std::isnan(q.w()) + std::isnan(q.x()) + std::isnan(q.y()) + std::isnan(q.z());
    if (nans > 0 && nans < 4)
      return r.fail("dataset opt_quat: row " + std::to_string(i) +
                    " is NaN in only some components (lost tracking is NaN in all four)");
    if (nans == 0) {
      if (!q.coeffs().allFinite()) return r.fail("dataset opt_quat: row " + std::to_string(i) + " is infinite");
      if (std::abs(q.norm() - 1.0) > kUnitTolerance)
        return r.fail("dataset opt_quat: row " + std::to_string(i) + " has norm " + num(q.norm()) +
                      ", not a unit quaternion");
    }
    if (t.movement[i] == 1) {
      first_moving = std::min(first_moving, i);
      scored += nans == 0;
    }
  }
  if (static_cast<double>(scored) < kMinScored_s * fs)
    return r.fail("dataset movement: " + std::to_string(scored) + " rows with movement TRUE and a reference (" +
                  num(static_cast<double>(scored) / fs) + " s), fewer than the " + num(kMinScored_s) +
                  " s the metric needs: too short");
  if (static_cast<double>(first_moving) < kMinStartup_s * fs)
    return r.fail("dataset movement: the first row with movement TRUE is row " + std::to_string(first_moving) + " (" +
                  num(static_cast<double>(first_moving) / fs) + " s), less than the " + num(kMinStartup_s) +
                  " s of data a filter starts from before it is scored: too short a start");
  return {};
}

}  // namespace

Result<BroadTrial> load_broad_trial(const std::string& path) {
  hdf5::QuietErrors quiet;
  TrialReader r(path);
  IMULAB_TRY(r.open());
  BroadTrial t;
  t.name = std::filesystem::path(path).stem().string();
  IMULAB_TRY_ASSIGN(t.sampling_rate_hz, r.sampling_rate_hz());
  IMULAB_TRY_ASSIGN(const hsize_t rows_gyr, r.matrix_rows("imu_gyr", 3));
  auto same_rows = [&](const char* name, hsize_t rows) -> Status {
    if (rows != rows_gyr)
      return r.fail(std::string("dataset ") + name + ": " + std::to_string(rows) + " rows, imu_gyr has " +
                    std::to_string(rows_gyr));
    return {};
  };
  // Every shape first, then the reads: a mismatch costs no memory.
  for (const char* name : {"imu_acc", "imu_mag"}) {
    IMULAB_TRY_ASSIGN(const hsize_t rows, r.matrix_rows(name, 3));
    IMULAB_TRY(same_rows(name, rows));
  }
  IMULAB_TRY_ASSIGN(const hsize_t rows_quat, r.matrix_rows("opt_quat", 4));
  IMULAB_TRY(same_rows("opt_quat", rows_quat));
  const auto n = static_cast<size_t>(rows_gyr);
  for (auto [name, v] : {std::pair{"imu_gyr", &t.gyr_rad_s}, std::pair{"imu_acc", &t.acc_mps2},
                         std::pair{"imu_mag", &t.mag_uT}}) {
    v->resize(n);
    if (n) IMULAB_TRY(r.read_matrix(name, v->data()->data()));
  }
  t.opt_quat.resize(n);
  if (n) IMULAB_TRY(r.read_matrix("opt_quat", t.opt_quat.data()->coeffs().data()));
  for (auto& q : t.opt_quat) {  // stored w, x, y, z (scalar first); Eigen keeps x, y, z, w
    const double* c = q.coeffs().data();
    q = Quat(c[0], c[1], c[2], c[3]);
  }
  IMULAB_TRY_ASSIGN(t.movement, r.movement(rows_gyr));
  IMULAB_TRY(check_trial(r, t));
  return t;
}

Result<std::vector<std::string>> list_broad_trials(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    return make_error(ErrorKind::InvalidArgument, "not a directory").with_device(dir);
  std::vector<std::string> out;
  for (const auto& entry : fs::directory_iterator(dir, ec))
    if (entry.is_regular_file() && entry.path().extension() == ".hdf5") out.push_back(entry.path().string());
  if (ec) return make_error(ErrorKind::Io, "cannot list the directory", ec.value()).with_device(dir);
  if (out.empty()) return make_error(ErrorKind::InvalidArgument, "no *.hdf5 trial files").with_device(dir);
  std::sort(out.begin(), out.end());
  return out;
}

ErrorAngles orientation_error(const Quat& est, const Quat& ref) {
  const Quat d = (est * ref.conjugate()).normalized();  // Eigen's product is Hamilton's
  const double w = std::abs(d.w()), z = std::abs(d.z());
  ErrorAngles e;
  e.total_deg = units::rad_to_deg(2.0 * std::acos(std::min(w, 1.0)));
  e.heading_deg = units::rad_to_deg(2.0 * std::atan2(z, w));  // = 2·atan(|d_z/d_w|), also at d_w = 0
  e.inclination_deg = units::rad_to_deg(2.0 * std::acos(std::min(std::sqrt(w * w + z * z), 1.0)));
  return e;
}

Status RmseAccumulator::add(size_t row, const Quat& est, const Quat& ref, uint8_t movement) {
  if (movement != 1) return {};
  if (has_nan(ref)) {
    ++counts_.reference_lost;
    return {};
  }
  if (has_nan(est))
    return make_error(ErrorKind::InvalidArgument, "metric: the estimate is not finite at sample " + std::to_string(row));
  const ErrorAngles e = orientation_error(est, ref);
  sum_total_ += e.total_deg * e.total_deg;
  sum_heading_ += e.heading_deg * e.heading_deg;
  sum_incl_ += e.inclination_deg * e.inclination_deg;
  ++counts_.samples;
  return {};
}

Result<Rmse> RmseAccumulator::result() const {
  if (counts_.samples == 0)
    return make_error(ErrorKind::InvalidArgument, "metric: no sample with movement == 1 and a reference");
  Rmse r = counts_;
  const double n = static_cast<double>(r.samples);
  r.total_deg = std::sqrt(sum_total_ / n);
  r.heading_deg = std::sqrt(sum_heading_ / n);
  r.inclination_deg = std::sqrt(sum_incl_ / n);
  return r;
}

Result<Rmse> broad_rmse(const std::vector<Quat>& est, const std::vector<Quat>& ref,
                        const std::vector<uint8_t>& movement) {
  if (est.size() != ref.size() || ref.size() != movement.size())
    return make_error(ErrorKind::InvalidArgument, "metric: " + std::to_string(est.size()) + " estimates, " +
                                                      std::to_string(ref.size()) + " references, " +
                                                      std::to_string(movement.size()) + " movement flags");
  RmseAccumulator acc;
  for (size_t i = 0; i < est.size(); ++i) IMULAB_TRY(acc.add(i, est[i], ref[i], movement[i]));
  return acc.result();
}

Result<BroadGroups> load_broad_groups(const std::string& path) {
  IMULAB_TRY_ASSIGN(const std::string text, read_text_file(path, "the BROAD trial list"));
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    return make_error(ErrorKind::Parse, e.what()).with_device(path);
  }
  auto bad = [&](const std::string& what) { return make_error(ErrorKind::Parse, what).with_device(path); };
  if (!j.is_object() || !j.contains("groups") || !j["groups"].is_array())
    return bad("key groups: missing or not a list");
  if (!j.contains("trials") || !j["trials"].is_object()) return bad("key trials: missing or not an object");
  BroadGroups g;
  std::set<std::string> known;
  for (const auto& group : j["groups"]) {
    if (!group.is_object() || !group.contains("name") || !group["name"].is_string())
      return bad("key groups: an entry without a name string");
    g.names.push_back(group["name"].get<std::string>());
    known.insert(g.names.back());
  }
  for (const auto& [trial, entry] : j["trials"].items()) {
    if (!entry.is_object() || !entry.contains("groups") || !entry["groups"].is_array())
      return bad("key trials." + trial + ".groups: missing or not a list");
    auto& list = g.groups_of_trial[trial];
    for (const auto& name : entry["groups"]) {
      if (!name.is_string() || !known.count(name.get<std::string>()))
        return bad("key trials." + trial + ".groups: " + name.dump() + " is not a group listed under groups");
      list.push_back(name.get<std::string>());
    }
  }
  return g;
}

Rmse mean_rmse(const std::vector<TrialScore>& scores) {
  Rmse m;
  for (const auto& s : scores) {
    m.total_deg += s.rmse.total_deg;
    m.heading_deg += s.rmse.heading_deg;
    m.inclination_deg += s.rmse.inclination_deg;
    m.samples += s.rmse.samples;
    m.reference_lost += s.rmse.reference_lost;
  }
  if (scores.empty()) return m;
  const double n = static_cast<double>(scores.size());
  m.total_deg /= n;
  m.heading_deg /= n;
  m.inclination_deg /= n;
  return m;
}

std::vector<GroupScore> group_means(const std::vector<TrialScore>& trials, const BroadGroups& groups) {
  std::vector<GroupScore> out;
  for (const auto& name : groups.names) {
    std::vector<TrialScore> members;
    for (const auto& t : trials) {
      auto it = groups.groups_of_trial.find(t.trial);
      if (it != groups.groups_of_trial.end() && std::find(it->second.begin(), it->second.end(), name) != it->second.end())
        members.push_back(t);
    }
    if (!members.empty()) out.push_back({name, members.size(), mean_rmse(members)});
  }
  return out;
}

}  // namespace imulab::eval
