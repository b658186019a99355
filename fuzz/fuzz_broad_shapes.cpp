// The BROAD trial reader's checks of shapes, types and values
// (src/eval/broad.cpp).
//
// Fuzzing HDF5 files byte by byte would mostly exercise libhdf5's own
// parser (not instrumented here, and not ours). Instead the fuzz input
// describes a well-formed HDF5 file: for each dataset the reader wants
// (imu_gyr, imu_acc, imu_mag, opt_quat, movement) whether it exists, its
// rank (0..3), dimensions, element type (float, double, signed/unsigned
// integers of 1..8 bytes, the BROAD enum or a broken one, a string) and
// values, and the root attribute sampling_rate likewise. The harness writes
// that file with the HDF5 API and hands it to load_broad_trial, which must
// accept exactly the shapes of the BROAD README (../shared/data/README.md:
// (N,3), (N,4), (N,), one double sampling_rate) holding a usable trial, and
// reject the rest with a one-line error.
//
// A usable trial is more than its shapes (broad.cpp check_trial): a rate of
// 1-100000 Hz, at least 1 s before the first moving row and 1 s of moving
// rows with a reference, finite values in SI units, no dead axis or clipped
// run, unit quaternions. Random values are none of that, so every choice
// here is made such that 0 (FuzzedDataProvider's false, the lowest of a
// range, and what it gives once the input is used up) is BROAD's form, and
// the values are a plausible motion the input only perturbs: gravity, a
// 45 µT field, a turning board, a turning unit reference, movement from the
// second second on, at a rate fitted to the rows (16 by default, up to
// 1200: 285.7 Hz, BROAD's, needs 572). A short input is an accepted trial;
// each choice off 0 moves one thing off it (a shape, a type, a unit, a NaN,
// a dead axis, a clipped run, a lost or broken reference, an early start).
#include <fuzzer/FuzzedDataProvider.h>
#include <hdf5.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "eval/broad.hpp"
#include "fuzz_common.hpp"

namespace {

enum class Kind { F64, F32, I8, U8, I16, I32, U32, I64, EnumBroad, EnumNoTrue, String, kCount };

hid_t make_type(Kind k) {
  switch (k) {
    case Kind::F64: return H5Tcopy(H5T_IEEE_F64LE);
    case Kind::F32: return H5Tcopy(H5T_IEEE_F32LE);
    case Kind::I8: return H5Tcopy(H5T_STD_I8LE);
    case Kind::U8: return H5Tcopy(H5T_STD_U8LE);
    case Kind::I16: return H5Tcopy(H5T_STD_I16LE);
    case Kind::I32: return H5Tcopy(H5T_STD_I32LE);
    case Kind::U32: return H5Tcopy(H5T_STD_U32LE);
    case Kind::I64: return H5Tcopy(H5T_STD_I64LE);
    case Kind::EnumBroad:
    case Kind::EnumNoTrue: {  // BROAD: an enum over int8 {FALSE=0, TRUE=1}
      hid_t t = H5Tenum_create(H5T_STD_I8LE);
      int8_t v = 0;
      H5Tenum_insert(t, "FALSE", &v);
      v = 1;
      H5Tenum_insert(t, k == Kind::EnumBroad ? "TRUE" : "MAYBE", &v);
      return t;
    }
    default: {
      hid_t t = H5Tcopy(H5T_C_S1);
      H5Tset_size(t, 4);
      return t;
    }
  }
}

// Values as raw bytes of the file type's size; the enum gets members 0/1
// mostly, so the reader's value check is reached both ways.
std::vector<unsigned char> raw_values(FuzzedDataProvider& in, hid_t type, Kind k, size_t n) {
  const size_t size = H5Tget_size(type);
  std::vector<unsigned char> v(n * size);
  for (size_t i = 0; i < n; ++i) {
    if (k == Kind::F64) {
      const double d = in.ConsumeBool() ? in.ConsumeFloatingPoint<double>() : in.ConsumeFloatingPointInRange(-10.0, 10.0);
      std::memcpy(&v[i * size], &d, 8);
    } else if (k == Kind::F32) {
      const float f = in.ConsumeFloatingPoint<float>();
      std::memcpy(&v[i * size], &f, 4);
    } else if (k == Kind::EnumBroad || k == Kind::EnumNoTrue) {
      v[i] = in.ConsumeIntegralInRange<uint8_t>(0, 2) == 2 ? in.ConsumeIntegral<uint8_t>() : in.ConsumeIntegralInRange<uint8_t>(0, 1);
    } else {
      for (size_t b = 0; b < size; ++b) v[i * size + b] = in.ConsumeIntegral<uint8_t>();
    }
  }
  return v;
}

enum class Field { Gyr, Acc, Mag, Quat, Movement };

constexpr double kPi = 3.14159265358979323846;
constexpr double kG = 9.80665;

// One byte of the input as a small perturbation in [-1, 1).
double wiggle(FuzzedDataProvider& in) { return in.ConsumeIntegral<int8_t>() / 128.0; }

// Plausible values (SI units, BROAD's) for a rows x cols dataset, row-major,
// then at most one flaw. cols is the dataset's own second dimension (1 for
// rank < 2), so an off-shape dataset still gets values.
std::vector<double> plausible(FuzzedDataProvider& in, Field f, size_t rows, size_t cols, double fs) {
  std::vector<double> v(rows * cols, 0.0);
  if (f == Field::Movement) {
    // TRUE from 1 s on (broad.cpp kMinStartup_s), or from elsewhere, or noise.
    const size_t natural = std::isfinite(fs) && fs >= 0.0 && fs < static_cast<double>(rows) ? static_cast<size_t>(std::ceil(fs)) : rows / 2;
    const int pick = in.ConsumeIntegralInRange<int>(0, 3);
    const size_t start = pick == 0 ? natural : pick == 1 ? in.ConsumeIntegralInRange<size_t>(0, natural) : in.ConsumeIntegralInRange<size_t>(0, rows);
    for (size_t i = 0; i < v.size(); ++i) v[i] = pick == 3 ? static_cast<double>(in.ConsumeBool()) : (i / cols >= start ? 1.0 : 0.0);
    return v;
  }
  for (size_t i = 0; i < rows; ++i) {
    const double t = static_cast<double>(i);
    if (f == Field::Quat && cols == 4) {
      // Turning about a tilted axis: a unit quaternion, scalar first.
      const double a = 0.05 * t + 0.01 * wiggle(in), half = 0.5 * a;
      double q[4] = {std::cos(half), 0.3 * std::sin(half), 0.2 * std::sin(half), 0.93 * std::sin(half)};
      const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
      for (int c = 0; c < 4; ++c) v[i * 4 + static_cast<size_t>(c)] = q[c] / norm;
      continue;
    }
    for (size_t c = 0; c < cols; ++c) {
      const double phase = 0.3 * t + 2.0 * static_cast<double>(c), w = wiggle(in);
      double x = 0.0;
      if (f == Field::Gyr) x = 2.0 * std::sin(phase) + 0.01 * w;  // rad/s: 115 °/s, within 250 °/s
      if (f == Field::Acc) x = (c == 2 ? kG : 0.0) + 0.5 * std::sin(phase) + 0.01 * w;  // m/s²
      if (f == Field::Mag) x = (c == 0 ? 20.0 : c == 2 ? -40.0 : 0.0) + 2.0 * std::sin(phase) + 0.1 * w;  // µT
      if (f == Field::Quat) x = w;  // off-shape: anything
      v[i * cols + c] = x;
    }
  }
  if (v.empty()) return v;
  const size_t r = in.ConsumeIntegralInRange<size_t>(0, rows - 1), c = in.ConsumeIntegralInRange<size_t>(0, cols - 1);
  switch (in.ConsumeIntegralInRange<int>(0, 8)) {
    case 0: break;  // none
    case 1: {  // a wrong unit (°/s, g, gauss, nT), as broad.cpp names them
      const double factor = f == Field::Gyr ? 180.0 / kPi : f == Field::Acc ? 1.0 / kG : f == Field::Mag ? (in.ConsumeBool() ? 0.01 : 1000.0) : 2.0;
      for (auto& x : v) x *= factor;
      break;
    }
    case 2: v[r * cols + c] = std::numeric_limits<double>::quiet_NaN(); break;
    case 3: v[r * cols + c] = (in.ConsumeBool() ? -1.0 : 1.0) * std::numeric_limits<double>::infinity(); break;
    case 4:  // a dead axis
      for (size_t i = 0; i < rows; ++i) v[i * cols + c] = v[c];
      break;
    case 5: {  // a run at the full scale: 250 °/s, 2 g (broad.cpp kMinFullScale*), 600 µT
      const double extreme = (in.ConsumeBool() ? -1.0 : 1.0) *
                             (f == Field::Gyr ? 250.0 * kPi / 180.0 : f == Field::Acc ? 2.0 * kG : 600.0) *
                             (1.0 + 0.01 * in.ConsumeIntegralInRange<int>(0, 3));
      const size_t run = 4 + in.ConsumeIntegralInRange<size_t>(0, 3);
      for (size_t i = r; i < std::min(rows, r + run); ++i) v[i * cols + c] = extreme;
      break;
    }
    case 6: {  // reference lost (NaN in all four, BROAD's marking: allowed) over some rows
      const size_t run = in.ConsumeIntegralInRange<size_t>(1, rows);
      for (size_t i = r; i < std::min(rows, r + run); ++i)
        for (size_t k = 0; k < cols; ++k) v[i * cols + k] = std::numeric_limits<double>::quiet_NaN();
      break;
    }
    case 7:  // one row off the unit sphere (or a spike)
      for (size_t k = 0; k < cols; ++k) v[r * cols + k] *= 1.0 + in.ConsumeFloatingPointInRange(-0.1, 0.1);
      break;
    default:  // scaled by anything
      const double factor = in.ConsumeFloatingPoint<double>();
      for (auto& x : v) x *= factor;
  }
  return v;
}

// The doubles in the file type k (little-endian integers, 0/1 enum members).
std::vector<unsigned char> encode(const std::vector<double>& v, hid_t type, Kind k) {
  const size_t size = H5Tget_size(type);
  std::vector<unsigned char> out(v.size() * size);
  for (size_t i = 0; i < v.size(); ++i) {
    unsigned char* p = &out[i * size];
    if (k == Kind::F64) {
      std::memcpy(p, &v[i], 8);
    } else if (k == Kind::F32) {
      const auto f = static_cast<float>(v[i]);
      std::memcpy(p, &f, 4);
    } else {
      const double x = std::isfinite(v[i]) ? std::clamp(v[i], -1e9, 1e9) : 0.0;
      auto n = static_cast<int64_t>(x);
      for (size_t b = 0; b < size && k != Kind::String; ++b, n >>= 8) p[b] = static_cast<unsigned char>(n & 0xff);
    }
  }
  return out;
}

void write_dataset(hid_t file, const char* name, Field f, FuzzedDataProvider& in, hsize_t n, hsize_t cols, double fs) {
  if (in.ConsumeIntegralInRange<int>(0, 15) == 15) return;  // absent
  const int natural_rank = f == Field::Movement ? 1 : 2;
  const int rank = in.ConsumeIntegralInRange<int>(0, 7) == 7 ? in.ConsumeIntegralInRange<int>(0, 3) : natural_rank;
  hsize_t dims[3] = {n, cols, 1};
  for (int i = 0; i < rank; ++i)
    if (in.ConsumeIntegralInRange<int>(0, 7) == 7) dims[i] = in.ConsumeIntegralInRange<hsize_t>(0, 6);  // off-shape
  const Kind natural = f == Field::Movement ? Kind::EnumBroad : Kind::F64;
  const auto kinds = static_cast<int>(Kind::kCount);
  const Kind k = static_cast<Kind>((static_cast<int>(natural) + in.ConsumeIntegralInRange<int>(0, kinds - 1)) % kinds);
  hid_t type = make_type(k);
  hid_t space = rank == 0 ? H5Screate(H5S_SCALAR) : H5Screate_simple(rank, dims, nullptr);
  hsize_t count = 1;
  for (int i = 0; i < rank; ++i) count *= dims[i];
  const size_t rows = rank == 0 ? 1 : static_cast<size_t>(dims[0]);
  const size_t row_len = rows == 0 ? 0 : static_cast<size_t>(count) / rows;
  hid_t ds = H5Dcreate2(file, name, type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const bool raw = in.ConsumeIntegralInRange<int>(0, 7) == 7;
  auto v = raw ? raw_values(in, type, k, static_cast<size_t>(count)) : encode(plausible(in, f, rows, row_len, fs), type, k);
  if (ds >= 0 && !v.empty()) H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  if (ds >= 0) H5Dclose(ds);
  H5Sclose(space);
  H5Tclose(type);
}

// The rate that fits n rows: 1 s of start and 1 s scored at least.
double pick_rate(FuzzedDataProvider& in, hsize_t n) {
  switch (in.ConsumeIntegralInRange<int>(0, 3)) {
    case 0: return std::max(1.0, static_cast<double>(n / 2) / (1.0 + in.ConsumeIntegralInRange<int>(0, 3)));
    case 1: return 2000.0 / 7.0;  // BROAD's
    case 2: return in.ConsumeFloatingPointInRange(0.0, 300.0);
    default: return in.ConsumeFloatingPoint<double>();
  }
}

void write_rate(hid_t file, FuzzedDataProvider& in, double fs) {
  const int form = in.ConsumeIntegralInRange<int>(0, 4);
  if (form == 1) return;  // absent
  const hsize_t two = 2;
  hid_t space = form == 2 ? H5Screate_simple(1, &two, nullptr) : H5Screate(H5S_SCALAR);
  hid_t type = form == 3 ? H5Tcopy(H5T_STD_I32LE) : form == 4 ? make_type(Kind::String) : H5Tcopy(H5T_IEEE_F64LE);
  hid_t attr = H5Acreate2(file, "sampling_rate", type, space, H5P_DEFAULT, H5P_DEFAULT);
  unsigned char buf[16] = {};
  std::memcpy(buf, &fs, 8);
  std::memcpy(buf + 8, &fs, 8);
  if (attr >= 0) {
    H5Awrite(attr, type, buf);
    H5Aclose(attr);
  }
  H5Tclose(type);
  H5Sclose(space);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace imulab;
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // the writer's own complaints are not findings
  static const std::string path = "/tmp/imulab-fuzz-broad-" + std::to_string(getpid()) + ".hdf5";
  FuzzedDataProvider in(data, size);
  const hsize_t n = in.ConsumeBool() ? in.ConsumeIntegralInRange<hsize_t>(0, 15) : 16 + in.ConsumeIntegralInRange<hsize_t>(0, 1184);
  const double fs = pick_rate(in, n);
  hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (file < 0) std::abort();
  write_rate(file, in, fs);
  write_dataset(file, "imu_gyr", Field::Gyr, in, n, 3, fs);
  write_dataset(file, "imu_acc", Field::Acc, in, n, 3, fs);
  write_dataset(file, "imu_mag", Field::Mag, in, n, 3, fs);
  write_dataset(file, "opt_quat", Field::Quat, in, n, 4, fs);
  write_dataset(file, "movement", Field::Movement, in, n, 1, fs);
  H5Fclose(file);

  auto r = eval::load_broad_trial(path);
  fuzz::check_result(r);
  if (r) {  // accepted: the shapes and the values the reader promises
    const auto& t = *r;
    const size_t rows = t.gyr_rad_s.size();
    auto fail = [](const char* what) {
      std::fprintf(stderr, "fuzz: accepted trial with %s\n", what);
      std::abort();
    };
    if (t.acc_mps2.size() != rows || t.mag_uT.size() != rows || t.opt_quat.size() != rows || t.movement.size() != rows)
      fail("inconsistent shapes");
    if (!(t.sampling_rate_hz >= 1.0 && t.sampling_rate_hz <= 100000.0)) fail("a rate outside 1-100000 Hz");
    size_t scored = 0, first_moving = rows;
    for (size_t i = 0; i < rows; ++i) {
      if (!t.gyr_rad_s[i].allFinite() || !t.acc_mps2[i].allFinite() || !t.mag_uT[i].allFinite()) fail("a value not finite");
      const auto& q = t.opt_quat[i];
      const bool lost = std::isnan(q.w()) && std::isnan(q.x()) && std::isnan(q.y()) && std::isnan(q.z());
      if (!lost && !(std::abs(q.norm() - 1.0) <= 1e-3)) fail("a reference quaternion neither unit nor lost");
      if (t.movement[i] > 1) fail("a movement flag neither 0 nor 1");
      if (t.movement[i] == 1) {
        first_moving = std::min(first_moving, i);
        scored += lost ? 0 : 1;
      }
    }
    if (static_cast<double>(scored) < t.sampling_rate_hz) fail("under 1 s of scored rows");
    if (static_cast<double>(first_moving) < t.sampling_rate_hz) fail("under 1 s before the first moving row");
  }
  return 0;
}
