// Test support for the IIO tests: a sysfs tree and device nodes in the
// kernel's layout (Documentation/ABI/testing/sysfs-bus-iio) in a temp dir,
// and the emulated stick read through the i2c drivers as the truth that
// fills them.
#pragma once

#include <gtest/gtest.h>
#include <stdlib.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "devices/stick/sensor_stick.hpp"
#include "iio/iio.hpp"
#include "sim/stick.hpp"

namespace imulab::iio::testing {

namespace fs = std::filesystem;


inline void put(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text << "\n";
}
inline std::string get(const fs::path& p) {
  std::ifstream in(p);
  std::string s;
  std::getline(in, s);
  return s;
}
inline std::string num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// A temp dir holding sys/ (the IIO devices) and dev/ (their nodes).
struct Tree {
  fs::path root;
  iio::Paths paths;
  Tree() {
    char tmpl[] = "/tmp/imulab_iio_XXXXXX";
    root = ::mkdtemp(tmpl);
    paths.sysfs_root = (root / "sys").string();
    paths.dev_root = (root / "dev").string();
    fs::create_directories(paths.sysfs_root);
    fs::create_directories(paths.dev_root);
  }
  ~Tree() { fs::remove_all(root); }
  fs::path dev(const std::string& d) const { return fs::path(paths.sysfs_root) / d; }

  // One device directory as the kernel lays it out. `types`/`indices` per
  // axis x, y, z; timestamp at index 3 when `with_timestamp`.
  void device(const std::string& dir, const std::string& name, const std::string& kind, double scale,
              std::array<std::string, 3> types = {"le:s16/16>>0", "le:s16/16>>0", "le:s16/16>>0"},
              std::array<int, 3> indices = {0, 1, 2}, bool with_timestamp = true) {
    put(dev(dir) / "name", name);
    put(dev(dir) / ("in_" + kind + "_scale"), num(scale));
    put(dev(dir) / "sampling_frequency", "100");
    put(dev(dir) / "buffer/enable", "0");
    put(dev(dir) / "buffer/length", "0");
    const char* axes[3] = {"x", "y", "z"};
    for (int k = 0; k < 3; ++k) {
      std::string ch = "in_" + kind + "_" + axes[k];
      put(dev(dir) / (ch + "_raw"), "0");
      put(dev(dir) / "scan_elements" / (ch + "_en"), "0");
      put(dev(dir) / "scan_elements" / (ch + "_type"), types[k]);
      put(dev(dir) / "scan_elements" / (ch + "_index"), std::to_string(indices[k]));
    }
    if (with_timestamp) {
      put(dev(dir) / "scan_elements/in_timestamp_en", "0");
      put(dev(dir) / "scan_elements/in_timestamp_type", "le:s64/64>>0");
      put(dev(dir) / "scan_elements/in_timestamp_index", "3");
      put(dev(dir) / "current_timestamp_clock", "realtime");
    }
    std::ofstream(fs::path(paths.dev_root) / dir);  // the character device: an empty regular file here
  }
  void raw(const std::string& dir, const std::string& kind, const std::array<int16_t, 3>& r) {
    const char* axes[3] = {"x", "y", "z"};
    for (int k = 0; k < 3; ++k) put(dev(dir) / ("in_" + kind + "_" + axes[k] + "_raw"), std::to_string(r[k]));
  }
};

// The emulated stick read through the i2c drivers: the ground truth.
struct Emulated {
  VirtualClock clock;
  std::unique_ptr<sim::EmulatedStick> stick;
  std::unique_ptr<devices::SensorStick> drivers;
  Emulated() {
    sim::StickConfig config;
    config.roll_deg = 20;
    config.pitch_deg = -35;
    config.yaw_deg = 70;
    stick = std::make_unique<sim::EmulatedStick>(config, clock);
    auto report = devices::probe_sensor_stick(stick->bus());
    std::vector<std::string> notes;
    auto opened = devices::SensorStick::open(stick->bus(), clock, report, devices::StickConfig{}, notes);
    if (!opened.ok()) throw std::runtime_error(opened.error().to_string());
    drivers = std::move(opened).value();
    auto first = drivers->wait_for_first_samples(Nanos(2'000'000'000));
    if (!first.ok()) throw std::runtime_error(first.error().to_string());
  }
  devices::StickReading next() {
    clock.sleep_for(Nanos(350'000'000));  // every chip has a new sample (the magnetometer at 15 Hz or 3 Hz)
    std::vector<Error> errors;
    auto r = drivers->poll(errors);
    if (!errors.empty()) throw std::runtime_error(errors.front().to_string());
    return r;
  }
  // The kernel's scale for each chip: the drivers' SI per count in the
  // kernel's units (gauss for the magnetometer).
  double accel_scale() { return drivers->accel()->mps2_per_lsb(); }
  double mag_scale_gauss() { return drivers->hmc5883l()->microtesla_per_lsb() / 100.0; }
  double gyro_scale() { return devices::itg3200::Itg3200::rad_s_per_lsb(); }
};

inline void expect_same(const devices::VectorSample& iio, const devices::VectorSample& truth) {
  EXPECT_EQ(iio.raw, truth.raw);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(iio.value[k], truth.value[k], 1e-12 * std::max(1.0, std::abs(truth.value[k])));
  EXPECT_EQ(iio.flags & ~devices::kFromFifo, truth.flags & ~devices::kFromFifo);
}

inline void append_scan_le(std::vector<uint8_t>& out, const std::array<int16_t, 3>& r, int64_t t_ns) {
  for (int16_t v : r) {
    out.push_back(static_cast<uint8_t>(static_cast<uint16_t>(v) & 0xFF));
    out.push_back(static_cast<uint8_t>(static_cast<uint16_t>(v) >> 8));
  }
  out.insert(out.end(), 2, 0);  // padding: the s64 timestamp sits at offset 8
  for (int b = 0; b < 8; ++b) out.push_back(static_cast<uint8_t>(static_cast<uint64_t>(t_ns) >> (8 * b)));
}

inline void append_file(const std::string& path, const uint8_t* p, size_t n) {
  std::ofstream f(path, std::ios::binary | std::ios::app);
  f.write(reinterpret_cast<const char*>(p), static_cast<std::streamsize>(n));
}

}  // namespace imulab::iio::testing
