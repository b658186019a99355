#include "broad_file.hpp"

#include <gtest/gtest.h>
#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "record/hdf5_handle.hpp"

namespace imulab::eval::test {
namespace {

using hdf5::Handle;

// Dataset creation properties: contiguous, or chunks of 4096 rows, deflated.
Handle creation(bool gzip, int rank, hsize_t rows, hsize_t cols) {
  Handle dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  if (gzip && rows > 0) {
    const hsize_t chunk[2] = {std::min<hsize_t>(rows, 4096), cols};
    H5Pset_chunk(dcpl.get(), rank, chunk);
    H5Pset_deflate(dcpl.get(), 1);
  }
  return dcpl;
}

void matrix(hid_t file, const std::string& name, const std::vector<double>& values, hsize_t cols, bool gzip,
            bool one_short) {
  const hsize_t dims[2] = {values.size() / cols - (one_short && !values.empty() ? 1 : 0), cols};
  Handle space(H5Screate_simple(2, dims, nullptr), H5Sclose);
  Handle dcpl = creation(gzip, 2, dims[0], cols);
  Handle ds(H5Dcreate2(file, name.c_str(), H5T_IEEE_F64LE, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT), H5Dclose);
  ASSERT_TRUE(ds.ok()) << name;
  ASSERT_GE(H5Dwrite(ds.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), 0) << name;
}

std::vector<double> flat(const std::vector<Vec3>& v, hsize_t cols) {
  std::vector<double> out;
  for (const auto& x : v)
    for (hsize_t c = 0; c < cols; ++c) out.push_back(x[static_cast<int>(c)]);
  return out;
}

}  // namespace

void write_broad_file(const std::string& path, const BroadTrial& t, const WriteOptions& o) {
  Handle file(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
  ASSERT_TRUE(file.ok()) << path;
  const auto out = [&](const std::string& name) { return !o.leave_out.count(name); };
  if (out("sampling_rate")) {
    Handle space(H5Screate(H5S_SCALAR), H5Sclose);
    Handle attr(H5Acreate2(file.get(), "sampling_rate", H5T_IEEE_F64LE, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    ASSERT_GE(H5Awrite(attr.get(), H5T_NATIVE_DOUBLE, &t.sampling_rate_hz), 0);
  }
  if (o.oversize_rows > 0) {  // chunks never written take no space: a huge shape in a small file
    const hsize_t dims[2] = {o.oversize_rows, 3};
    Handle space(H5Screate_simple(2, dims, nullptr), H5Sclose);
    Handle dcpl = creation(true, 2, dims[0], 3);
    Handle ds(H5Dcreate2(file.get(), "imu_gyr", H5T_IEEE_F64LE, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT), H5Dclose);
    ASSERT_TRUE(ds.ok());
  }
  for (const auto& [name, v] : {std::pair{"imu_gyr", &t.gyr_rad_s}, std::pair{"imu_acc", &t.acc_mps2},
                                std::pair{"imu_mag", &t.mag_uT}}) {
    if (o.oversize_rows > 0 && std::string(name) == "imu_gyr") continue;
    const hsize_t cols = o.two_column_dataset == name ? 2 : 3;
    if (out(name)) matrix(file.get(), name, flat(*v, cols), cols, o.gzip, o.short_dataset == name);
  }
  if (out("opt_quat")) {
    std::vector<double> q;
    for (const auto& x : t.opt_quat) q.insert(q.end(), {x.w(), x.x(), x.y(), x.z()});
    matrix(file.get(), "opt_quat", q, 4, o.gzip, o.short_dataset == "opt_quat");
  }
  if (!out("movement")) return;
  std::vector<int8_t> m(t.movement.begin(), t.movement.end());
  if (o.movement_value_override >= 0)
    for (auto& v : m)
      if (v == 1) {
        v = static_cast<int8_t>(o.movement_value_override);
        break;
      }
  const hsize_t n = m.size();
  Handle space(H5Screate_simple(1, &n, nullptr), H5Sclose);
  Handle type(o.movement_as_enum ? H5Tenum_create(H5T_NATIVE_INT8) : H5Tcopy(H5T_NATIVE_UINT8), H5Tclose);
  if (o.movement_as_enum) {
    const int8_t f = 0, tr = 1;
    H5Tenum_insert(type.get(), "FALSE", &f);
    H5Tenum_insert(type.get(), "TRUE", &tr);
  }
  Handle dcpl = creation(o.gzip, 1, n, 1);
  Handle ds(H5Dcreate2(file.get(), "movement", type.get(), space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT), H5Dclose);
  ASSERT_TRUE(ds.ok());
  ASSERT_GE(H5Dwrite(ds.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, m.data()), 0);
}

BroadTrial synthetic_trial(const std::string& name, double rate_hz, double heading_offset_rad) {
  BroadTrial t;
  t.name = name;
  t.sampling_rate_hz = rate_hz;
  const double ts = 1.0 / rate_hz;
  const Vec3 rate(0.3, -0.2, 0.5);
  const Quat start(Eigen::AngleAxisd(0.4, Vec3(1.0, 2.0, 0.5).normalized()));
  const Quat offset(Eigen::AngleAxisd(heading_offset_rad, Vec3::UnitZ()));
  const auto n = static_cast<size_t>(std::llround(30.0 * rate_hz));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (size_t i = 0; i < n; ++i) {
    const double tm = static_cast<double>(i) * ts;
    // Turning during (5, 25] s: sample i's rate is the mean over the period before it.
    const bool turning = tm > 5.0 + 1e-9 && tm <= 25.0 + 1e-9;
    const double turned_s = std::clamp(tm - 5.0, 0.0, 20.0);
    const Quat q = (start * Quat(Eigen::AngleAxisd(rate.norm() * turned_s, rate.normalized()))).normalized();
    t.gyr_rad_s.push_back(turning ? rate : Vec3::Zero());
    t.acc_mps2.push_back(q.conjugate() * Vec3(0.0, 0.0, 9.81));
    t.mag_uT.push_back(q.conjugate() * Vec3(0.0, 20.0, -40.0));
    t.movement.push_back(tm >= 5.0 && tm <= 25.0 ? 1 : 0);
    const bool lost = i >= n / 2 && i < n / 2 + 10;
    t.opt_quat.push_back(lost ? Quat(nan, nan, nan, nan) : offset * q);
  }
  return t;
}

}  // namespace imulab::eval::test
