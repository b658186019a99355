// The BROAD trial reader's checks of shapes and types (src/eval/broad.cpp).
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
// (N,3), (N,4), (N,), one double sampling_rate) and reject the rest with a
// one-line error.
#include <fuzzer/FuzzedDataProvider.h>
#include <hdf5.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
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
std::vector<unsigned char> values(FuzzedDataProvider& in, hid_t type, Kind k, size_t n) {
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

void write_dataset(hid_t file, const char* name, FuzzedDataProvider& in, hsize_t n, hsize_t cols) {
  if (!in.ConsumeBool()) return;  // absent
  const int rank = in.ConsumeIntegralInRange<int>(0, 3);
  hsize_t dims[3] = {n, cols, 1};
  for (int i = 0; i < rank; ++i)
    if (in.ConsumeIntegralInRange<int>(0, 7) == 0) dims[i] = in.ConsumeIntegralInRange<hsize_t>(0, 6);  // off-shape
  const Kind k = static_cast<Kind>(in.ConsumeIntegralInRange<int>(0, static_cast<int>(Kind::kCount) - 1));
  hid_t type = make_type(k);
  hid_t space = rank == 0 ? H5Screate(H5S_SCALAR) : H5Screate_simple(rank, dims, nullptr);
  hsize_t count = 1;
  for (int i = 0; i < rank; ++i) count *= dims[i];
  hid_t ds = H5Dcreate2(file, name, type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  auto v = values(in, type, k, static_cast<size_t>(count));
  if (ds >= 0 && !v.empty()) H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  if (ds >= 0) H5Dclose(ds);
  H5Sclose(space);
  H5Tclose(type);
}

void write_rate(hid_t file, FuzzedDataProvider& in) {
  const int form = in.ConsumeIntegralInRange<int>(0, 4);
  if (form == 0) return;  // absent
  const hsize_t two = 2;
  hid_t space = form == 2 ? H5Screate_simple(1, &two, nullptr) : H5Screate(H5S_SCALAR);
  hid_t type = form == 3 ? H5Tcopy(H5T_STD_I32LE) : form == 4 ? make_type(Kind::String) : H5Tcopy(H5T_IEEE_F64LE);
  hid_t attr = H5Acreate2(file, "sampling_rate", type, space, H5P_DEFAULT, H5P_DEFAULT);
  unsigned char buf[16] = {};
  const double fs = in.ConsumeBool() ? 2000.0 / 7.0 : in.ConsumeFloatingPoint<double>();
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
  const hsize_t n = in.ConsumeIntegralInRange<hsize_t>(0, 16);
  hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (file < 0) std::abort();
  write_rate(file, in);
  write_dataset(file, "imu_gyr", in, n, 3);
  write_dataset(file, "imu_acc", in, n, 3);
  write_dataset(file, "imu_mag", in, n, 3);
  write_dataset(file, "opt_quat", in, n, 4);
  write_dataset(file, "movement", in, n, 1);
  H5Fclose(file);

  auto r = eval::load_broad_trial(path);
  fuzz::check_result(r);
  if (r) {  // accepted: the shapes the reader promises
    const auto& t = *r;
    const size_t rows = t.gyr_rad_s.size();
    if (t.acc_mps2.size() != rows || t.mag_uT.size() != rows || t.opt_quat.size() != rows || t.movement.size() != rows ||
        !std::isfinite(t.sampling_rate_hz) || t.sampling_rate_hz <= 0.0) {
      std::fprintf(stderr, "fuzz: accepted trial with inconsistent shapes\n");
      std::abort();
    }
  }
  return 0;
}
