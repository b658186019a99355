// The Linux IIO backend: when the kernel's own drivers (adxl345, hmc5843 —
// which also binds the HMC5883L —, itg3200) own the chips, read them through
// the IIO sysfs ABI and the buffered character device instead of i2c-dev,
// handing out the same devices::SensorSample (types, SI units, counters,
// times) as the i2c drivers, so everything downstream is unchanged.
//
// Layout (Documentation/ABI/testing/sysfs-bus-iio):
//   <sysfs_root>/iio:deviceN/name                   "adxl345", "hmc5883l", "itg3200"
//   .../in_accel_{x,y,z}_raw, in_accel_scale        counts, m/s² per count
//   .../in_magn_{x,y,z}_raw, in_magn_scale          counts, gauss per count
//   .../in_anglvel_{x,y,z}_raw, in_anglvel_scale    counts, rad/s per count
//   .../in_temp_raw, _offset, _scale                (raw + offset) * scale = m°C
//   .../sampling_frequency                          Hz
//   .../scan_elements/<ch>_en, _type, _index        the buffered scan's layout
//   .../buffer/enable, buffer/length
//   <dev_root>/iio:deviceN                          binary scans
// Both roots are injectable so tests run on a constructed tree.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/result.hpp"
#include "core/time.hpp"
#include "devices/sample.hpp"

namespace imulab::iio {

struct Paths {
  std::string sysfs_root = "/sys/bus/iio/devices";
  std::string dev_root = "/dev";
};

// A scan element's storage, "[be|le]:[s|u]bits/storagebits[Xrepeat][>>shift]".
struct ScanType {
  bool big_endian = false;
  bool is_signed = true;
  unsigned bits = 16;
  unsigned storage_bits = 16;
  unsigned repeat = 1;
  unsigned shift = 0;
  size_t bytes() const { return storage_bits / 8 * repeat; }
};
Result<ScanType> parse_scan_type(std::string_view text);
// The value of one element at `p` (storage_bits/8 bytes): shifted, masked
// to `bits`, sign-extended when signed.
int64_t decode_element(const uint8_t* p, const ScanType& type);

// One enabled element of a scan and where it sits.
struct ScanElement {
  std::string channel;  // "in_accel_x", "in_timestamp"
  unsigned index = 0;
  ScanType type;
  size_t offset = 0;    // bytes from the start of the scan
};
// Sorts by index and places each element at a multiple of its own storage
// size, as the kernel's iio_compute_scan_bytes does; returns the scan size
// (padded to the largest element).
size_t layout_scan(std::vector<ScanElement>& elements);

// The 7-bit I2C address of the device's parent client (sysfs
// .../i2c-B/B-00AA/iio:deviceN), when the directory resolves to one.
std::optional<uint16_t> i2c_address(const Paths& paths, const std::string& dir);

// The trigger names under sysfs_root/triggerN/name.
std::vector<std::string> list_triggers(const Paths& paths);

// A device directory found by name.
struct Found {
  std::string dir;      // "iio:device0"
  std::string name;     // its `name` file, trimmed
};
// Every iio:deviceN under the root (an unreadable `name` is skipped).
Result<std::vector<Found>> list_devices(const Paths& paths);

// The three sensors the kernel names the stick's chips by.
struct SensorSpec {
  devices::SensorId sensor;
  const char* kind;                  // "accel" | "magn" | "anglvel"
  std::vector<std::string> names;    // driver names that bind the chip
  double si_per_kernel_unit;         // 1 (m/s², rad/s), 100 µT per gauss
};
const SensorSpec& spec(devices::SensorId sensor);

// One chip as the kernel presents it.
class IioSensor {
 public:
  // Reads the scale (and temperature calibration for the gyroscope) from
  // `<root>/<dir>`. Errors name the file and the errno.
  static Result<IioSensor> open(const Paths& paths, const Found& found, devices::SensorId sensor);

  devices::SensorId sensor() const { return sensor_; }
  const std::string& dir() const { return dir_; }
  const std::string& name() const { return name_; }
  double scale_si() const { return scale_si_; }  // SI units per count
  Result<double> sampling_frequency_hz() const;
  Status set_sampling_frequency_hz(double hz);

  // One-shot: reads the three _raw files (and the temperature) now; the
  // sample is stamped on `clock` after the last read, as the i2c drivers do.
  Result<devices::SensorSample> read_oneshot(Clock& clock);

  // Buffered: enables the three axes (and in_timestamp when offered),
  // sets the trigger (below), buffer/length, enables the buffer and opens
  // <dev_root>/<dir> non-blocking.
  // Trigger: a driver that fills its buffer from a trigger (hmc5843's
  // triggered buffer, itg3200's data-ready) fills nothing until
  // trigger/current_trigger names one. `trigger` given: written there. Not
  // given and current_trigger empty: the device's own trigger, the one
  // named "<name>-dev<N>" (the kernel's iio_trigger_alloc convention for a
  // driver's data-ready trigger) under sysfs_root/triggerM, when there is
  // one. `note` (when not null) says what was done, or that no trigger is
  // set. A device without trigger/current_trigger needs none (its own FIFO
  // interrupt, e.g. the adxl345's).
  Status start_buffer(unsigned length_scans, const std::optional<std::string>& trigger = std::nullopt,
                      std::string* note = nullptr);
  // Reads every complete scan available (never blocks) into `out`; a scan
  // without a timestamp element is stamped on `clock`. A partial scan is
  // kept for the next call.
  Status read_buffered(Clock& clock, std::vector<devices::SensorSample>& out);
  // Disables the buffer and closes the device node.
  Status stop_buffer();
  // The kernel stamps scans on the clock named in current_timestamp_clock
  // (start_buffer asks for "monotonic"); sample.t = stamp + this offset, so
  // a caller whose clock has another epoch aligns them (0 by default).
  void set_timestamp_offset(Nanos offset) { timestamp_offset_ = offset; }
  size_t scan_bytes() const { return scan_bytes_; }
  const std::vector<ScanElement>& scan_layout() const { return layout_; }

  IioSensor(IioSensor&& other) noexcept;
  IioSensor& operator=(IioSensor&& other) noexcept;
  IioSensor(const IioSensor&) = delete;
  IioSensor& operator=(const IioSensor&) = delete;
  ~IioSensor();

 private:
  IioSensor() = default;
  std::string attr(const std::string& name) const { return root_ + "/" + dir_ + "/" + name; }
  devices::SensorSample make_sample(Nanos t, const std::array<int64_t, 3>& raw, std::optional<double> temp_c);

  Paths paths_;
  std::string root_;
  std::string dir_;
  std::string name_;
  devices::SensorId sensor_ = devices::SensorId::Accel;
  double scale_si_ = 0.0;
  // Temperature (gyroscope): (raw + offset) * scale m°C, when the files exist.
  std::optional<double> temp_offset_, temp_scale_;
  devices::DeviceCounters counters_;
  uint64_t sequence_ = 0;
  int fd_ = -1;
  std::vector<ScanElement> layout_;
  size_t scan_bytes_ = 0;
  std::vector<uint8_t> pending_;
  Nanos timestamp_offset_{0};
};

// The stick through IIO: each sensor found by its driver's name; absent
// ones are left out with a note. Fails only when none is found, saying where
// it looked.
struct IioStick {
  std::vector<IioSensor> sensors;
  std::vector<std::string> notes;
  IioSensor* find(devices::SensorId s);
};
Result<IioStick> open_stick(const Paths& paths);

// Small sysfs helpers (exposed for tests): a file's text trimmed of the
// trailing newline, a number from it, writing a value. Errors name the
// file and carry errno.
Result<std::string> read_text(const std::string& path);
Result<double> read_number(const std::string& path);
Status write_text(const std::string& path, const std::string& value);

}  // namespace imulab::iio
