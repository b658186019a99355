#include "iio/iio.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <limits.h>
#include <stdlib.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

namespace imulab::iio {

namespace {

Error file_error(ErrorKind kind, const std::string& path, const std::string& what, int err) {
  // Error::to_string adds the errno and its text.
  Error e = make_error(kind, what, err);
  e.device = path;
  return e;
}

}  // namespace

Result<std::string> read_text(const std::string& path) {
  int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return file_error(ErrorKind::Io, path, "cannot open", errno);
  std::string text;
  char buf[256];
  for (;;) {
    ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0) {
      if (errno == EINTR) continue;
      int err = errno;
      ::close(fd);
      return file_error(ErrorKind::Io, path, "cannot read", err);
    }
    if (n == 0) break;
    text.append(buf, static_cast<size_t>(n));
  }
  ::close(fd);
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ' || text.back() == '\r')) text.pop_back();
  return text;
}

Result<double> read_number(const std::string& path) {
  IMULAB_TRY_ASSIGN(std::string text, read_text(path));
  const char* begin = text.c_str();
  char* end = nullptr;
  errno = 0;
  double v = std::strtod(begin, &end);
  if (end == begin || *end != '\0' || errno == ERANGE || !std::isfinite(v))
    return file_error(ErrorKind::Parse, path, "not a number: '" + text + "'", 0);
  return v;
}

Status write_text(const std::string& path, const std::string& value) {
  // O_TRUNC: a regular file standing in for the sysfs attribute gets the
  // value alone; sysfs ignores it.
  int fd = ::open(path.c_str(), O_WRONLY | O_TRUNC | O_CLOEXEC);
  if (fd < 0) return file_error(ErrorKind::Io, path, "cannot open for writing", errno);
  std::string line = value + "\n";
  ssize_t n = ::write(fd, line.data(), line.size());
  int err = errno;
  ::close(fd);
  if (n != static_cast<ssize_t>(line.size())) return file_error(ErrorKind::Io, path, "cannot write '" + value + "'", n < 0 ? err : EIO);
  return {};
}

Result<ScanType> parse_scan_type(std::string_view text) {
  // [be|le]:[s|u]bits/storagebits[Xrepeat][>>shift] (sysfs-bus-iio, *_type)
  auto bad = [&](const char* why) {
    return make_error(ErrorKind::Parse, "scan type '" + std::string(text) + "': " + why);
  };
  ScanType t;
  if (text.size() < 3 || text[2] != ':') return bad("expected be: or le:");
  if (text.substr(0, 2) == "be") t.big_endian = true;
  else if (text.substr(0, 2) == "le") t.big_endian = false;
  else return bad("expected be: or le:");
  size_t i = 3;
  if (i >= text.size() || (text[i] != 's' && text[i] != 'u')) return bad("expected s or u");
  t.is_signed = text[i] == 's';
  ++i;
  auto number = [&](unsigned& out) {
    size_t start = i;
    unsigned v = 0;
    while (i < text.size() && text[i] >= '0' && text[i] <= '9') {
      v = v * 10 + static_cast<unsigned>(text[i] - '0');
      if (v > 1024) return false;
      ++i;
    }
    out = v;
    return i > start;
  };
  if (!number(t.bits)) return bad("expected the number of bits");
  if (i >= text.size() || text[i] != '/') return bad("expected /storagebits");
  ++i;
  if (!number(t.storage_bits)) return bad("expected storagebits");
  if (i < text.size() && text[i] == 'X') {
    ++i;
    if (!number(t.repeat) || t.repeat == 0) return bad("expected a repeat count");
  }
  if (i < text.size()) {
    if (text.substr(i, 2) != ">>") return bad("expected >>shift");
    i += 2;
    if (!number(t.shift)) return bad("expected a shift");
  }
  if (i != text.size()) return bad("trailing characters");
  if (t.storage_bits != 8 && t.storage_bits != 16 && t.storage_bits != 32 && t.storage_bits != 64)
    return bad("storagebits must be 8, 16, 32 or 64");
  if (t.bits == 0 || t.bits + t.shift > t.storage_bits) return bad("bits + shift exceed storagebits");
  return t;
}

int64_t decode_element(const uint8_t* p, const ScanType& type) {
  size_t n = type.storage_bits / 8;
  uint64_t v = 0;
  for (size_t k = 0; k < n; ++k) {
    uint64_t byte = p[type.big_endian ? k : n - 1 - k];
    v = (v << 8) | byte;
  }
  v >>= type.shift;
  if (type.bits < 64) {
    uint64_t mask = (uint64_t{1} << type.bits) - 1;
    v &= mask;
    if (type.is_signed && (v & (uint64_t{1} << (type.bits - 1))) != 0) v |= ~mask;
  }
  return static_cast<int64_t>(v);
}

size_t layout_scan(std::vector<ScanElement>& elements) {
  std::sort(elements.begin(), elements.end(), [](const ScanElement& a, const ScanElement& b) { return a.index < b.index; });
  size_t offset = 0, largest = 1;
  for (auto& e : elements) {
    // Each element is aligned to its own storage size (one repeat), as the
    // kernel lays out the scan (iio_compute_scan_bytes, industrialio-buffer.c).
    size_t align = e.type.storage_bits / 8;
    if (offset % align != 0) offset += align - offset % align;
    e.offset = offset;
    offset += e.type.bytes();
    largest = std::max(largest, align);
  }
  if (offset % largest != 0) offset += largest - offset % largest;
  return offset;
}

Result<std::vector<Found>> list_devices(const Paths& paths) {
  DIR* d = ::opendir(paths.sysfs_root.c_str());
  if (d == nullptr) return file_error(ErrorKind::Io, paths.sysfs_root, "cannot list IIO devices", errno);
  std::vector<Found> found;
  while (dirent* entry = ::readdir(d)) {
    std::string dir = entry->d_name;
    if (dir.rfind("iio:device", 0) != 0) continue;
    auto name = read_text(paths.sysfs_root + "/" + dir + "/name");
    if (!name.ok()) continue;
    found.push_back({dir, name.value()});
  }
  ::closedir(d);
  // iio:device2 before iio:device10: by number, so the choice is stable.
  std::sort(found.begin(), found.end(), [](const Found& a, const Found& b) {
    return std::atoi(a.dir.c_str() + 10) < std::atoi(b.dir.c_str() + 10);
  });
  return found;
}

const SensorSpec& spec(devices::SensorId sensor) {
  // Driver names: drivers/iio/accel/adxl345_i2c.c ("adxl345"),
  // drivers/iio/magnetometer/hmc5843_i2c.c (one per part: "hmc5843",
  // "hmc5883", "hmc5883l", "hmc5983"), drivers/iio/gyro/itg3200_core.c
  // ("itg3200"). The kernel's magnetometer unit is the gauss (sysfs-bus-iio
  // in_magn_raw): 1 G = 100 µT, the unit the i2c driver gives.
  static const SensorSpec accel{devices::SensorId::Accel, "accel", {"adxl345"}, 1.0};
  static const SensorSpec mag{devices::SensorId::Mag, "magn", {"hmc5883l", "hmc5883", "hmc5843", "hmc5983"}, 100.0};
  static const SensorSpec gyro{devices::SensorId::Gyro, "anglvel", {"itg3200"}, 1.0};
  switch (sensor) {
    case devices::SensorId::Accel: return accel;
    case devices::SensorId::Mag: return mag;
    case devices::SensorId::Gyro: return gyro;
  }
  return accel;
}

Result<IioSensor> IioSensor::open(const Paths& paths, const Found& found, devices::SensorId sensor) {
  IioSensor s;
  s.paths_ = paths;
  s.root_ = paths.sysfs_root;
  s.dir_ = found.dir;
  s.name_ = found.name;
  s.sensor_ = sensor;
  const SensorSpec& sp = spec(sensor);
  std::string kind = sp.kind;
  // Shared scale first (in_accel_scale); some drivers give one per axis.
  auto scale = read_number(s.attr("in_" + kind + "_scale"));
  if (!scale.ok() && scale.error().errno_value == ENOENT) scale = read_number(s.attr("in_" + kind + "_x_scale"));
  if (!scale.ok()) return std::move(scale.error());
  if (!(scale.value() > 0.0))
    return file_error(ErrorKind::Parse, s.attr("in_" + kind + "_scale"), "scale must be positive", 0);
  s.scale_si_ = scale.value() * sp.si_per_kernel_unit;
  if (sensor == devices::SensorId::Gyro) {
    auto ts = read_number(s.attr("in_temp_scale"));
    if (ts.ok()) {
      auto to = read_number(s.attr("in_temp_offset"));
      s.temp_scale_ = ts.value();
      s.temp_offset_ = to.ok() ? to.value() : 0.0;
    }
  }
  return s;
}

IioSensor::IioSensor(IioSensor&& o) noexcept { *this = std::move(o); }
IioSensor& IioSensor::operator=(IioSensor&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) ::close(fd_);
    paths_ = std::move(o.paths_);
    root_ = std::move(o.root_);
    dir_ = std::move(o.dir_);
    name_ = std::move(o.name_);
    sensor_ = o.sensor_;
    scale_si_ = o.scale_si_;
    temp_offset_ = o.temp_offset_;
    temp_scale_ = o.temp_scale_;
    counters_ = o.counters_;
    sequence_ = o.sequence_;
    fd_ = o.fd_;
    o.fd_ = -1;
    layout_ = std::move(o.layout_);
    scan_bytes_ = o.scan_bytes_;
    pending_ = std::move(o.pending_);
    timestamp_offset_ = o.timestamp_offset_;
  }
  return *this;
}
IioSensor::~IioSensor() {
  if (fd_ >= 0) ::close(fd_);
}

Result<double> IioSensor::sampling_frequency_hz() const { return read_number(attr("sampling_frequency")); }

Status IioSensor::set_sampling_frequency_hz(double hz) {
  std::ostringstream text;
  text << hz;
  return write_text(attr("sampling_frequency"), text.str());
}

devices::SensorSample IioSensor::make_sample(Nanos t, const std::array<int64_t, 3>& raw, std::optional<double> temp_c) {
  devices::SensorSample out;
  out.sensor = sensor_;
  out.sample.t = t;
  for (size_t k = 0; k < 3; ++k) {
    // The stick's chips are 16-bit (ADXL345 13-bit full resolution, HMC5883L
    // 12-bit, ITG-3200 16-bit), so the kernel's raw fits the i2c drivers'
    // int16 counts; anything wider is clipped and flagged as saturated.
    int64_t r = std::clamp<int64_t>(raw[k], INT16_MIN, INT16_MAX);
    if (r != raw[k]) out.sample.flags |= (devices::kSaturatedX << k);
    out.sample.raw[k] = static_cast<int16_t>(r);
    out.sample.value[static_cast<Eigen::Index>(k)] = static_cast<double>(raw[k]) * scale_si_;
  }
  // The HMC5883L marks an overflowed axis as -4096 (datasheet p. 15); the
  // kernel passes the count through, so the flag is the i2c driver's.
  if (sensor_ == devices::SensorId::Mag) {
    for (size_t k = 0; k < 3; ++k) {
      if (raw[k] == -4096) {
        out.sample.flags |= devices::kOverflow | (devices::kSaturatedX << k);
        out.sample.value[static_cast<Eigen::Index>(k)] = std::nan("");
      }
    }
    if ((out.sample.flags & devices::kOverflow) != 0) ++counters_.overflows;
  }
  if (out.sample.saturated()) ++counters_.saturated;
  ++counters_.samples;
  out.sample.counters = counters_;
  out.temperature_c = temp_c;
  out.sequence = sequence_++;
  return out;
}

Result<devices::SensorSample> IioSensor::read_oneshot(Clock& clock) {
  std::string kind = spec(sensor_).kind;
  std::array<int64_t, 3> raw{};
  static constexpr const char* kAxes[3] = {"x", "y", "z"};
  for (size_t k = 0; k < 3; ++k) {
    auto v = read_number(attr("in_" + kind + "_" + kAxes[k] + "_raw"));
    if (!v.ok()) {
      ++counters_.bus_errors;
      return std::move(v.error());
    }
    raw[k] = static_cast<int64_t>(std::llround(v.value()));
  }
  std::optional<double> temp_c;
  if (temp_scale_) {
    auto tr = read_number(attr("in_temp_raw"));
    if (!tr.ok()) {
      ++counters_.bus_errors;
      return std::move(tr.error());
    }
    // sysfs-bus-iio: temperature in milli degrees Celsius after offset and scale.
    temp_c = (tr.value() + *temp_offset_) * *temp_scale_ / 1000.0;
  }
  return make_sample(clock.now(), raw, temp_c);
}

std::optional<uint16_t> i2c_address(const Paths& paths, const std::string& dir) {
  char resolved[PATH_MAX];
  const std::string link = paths.sysfs_root + "/" + dir;
  if (::realpath(link.c_str(), resolved) == nullptr) return std::nullopt;
  std::string parent(resolved);
  const auto slash = parent.find_last_of('/');
  if (slash == std::string::npos || slash == 0) return std::nullopt;
  parent.resize(slash);
  const std::string client = parent.substr(parent.find_last_of('/') + 1);  // "1-0053"
  const auto dash = client.find('-');
  if (dash == std::string::npos || dash == 0 || client.size() != dash + 5) return std::nullopt;
  unsigned address = 0;
  for (size_t i = dash + 1; i < client.size(); ++i) {
    const char c = client[i];
    const int digit = (c >= '0' && c <= '9') ? c - '0' : (c >= 'a' && c <= 'f') ? c - 'a' + 10 : -1;
    if (digit < 0) return std::nullopt;
    address = address * 16 + static_cast<unsigned>(digit);
  }
  for (size_t i = 0; i < dash; ++i)
    if (client[i] < '0' || client[i] > '9') return std::nullopt;
  if (address > 0x7F) return std::nullopt;
  return static_cast<uint16_t>(address);
}

std::vector<std::string> list_triggers(const Paths& paths) {
  std::vector<std::string> out;
  DIR* d = ::opendir(paths.sysfs_root.c_str());
  if (d == nullptr) return out;
  while (dirent* entry = ::readdir(d)) {
    const std::string dir = entry->d_name;
    if (dir.rfind("trigger", 0) != 0) continue;
    auto name = read_text(paths.sysfs_root + "/" + dir + "/name");
    if (name.ok()) out.push_back(name.value());
  }
  ::closedir(d);
  std::sort(out.begin(), out.end());
  return out;
}

Status IioSensor::start_buffer(unsigned length_scans, const std::optional<std::string>& trigger, std::string* note) {
  std::string kind = spec(sensor_).kind;
  std::string se = root_ + "/" + dir_ + "/scan_elements/";
  std::vector<std::string> channels = {"in_" + kind + "_x", "in_" + kind + "_y", "in_" + kind + "_z"};
  // The timestamp is optional: without it a scan is stamped when read.
  if (::access((se + "in_timestamp_en").c_str(), F_OK) == 0) channels.push_back("in_timestamp");
  // The buffer must be off while the scan is configured (sysfs-bus-iio).
  IMULAB_TRY(write_text(attr("buffer/enable"), "0"));
  layout_.clear();
  for (const auto& ch : channels) {
    IMULAB_TRY(write_text(se + ch + "_en", "1"));
    IMULAB_TRY_ASSIGN(std::string type_text, read_text(se + ch + "_type"));
    auto type = parse_scan_type(type_text);
    if (!type.ok()) return std::move(type.error()).with_device(se + ch + "_type");
    IMULAB_TRY_ASSIGN(double index, read_number(se + ch + "_index"));
    layout_.push_back({ch, static_cast<unsigned>(index), type.value(), 0});
  }
  scan_bytes_ = layout_scan(layout_);
  const std::string current_trigger = attr("trigger/current_trigger");
  if (::access(current_trigger.c_str(), F_OK) != 0) {
    if (trigger)
      return file_error(ErrorKind::InvalidArgument, current_trigger,
                        "--iio-trigger given, but the device takes no trigger", ENOENT);
    if (note) *note = name_ + " at " + dir_ + ": no trigger/current_trigger (the driver fills its buffer itself)";
  } else if (trigger) {
    IMULAB_TRY(write_text(current_trigger, *trigger));
    if (note) *note = name_ + " at " + dir_ + ": trigger set to " + *trigger;
  } else {
    IMULAB_TRY_ASSIGN(const std::string set, read_text(current_trigger));
    // The driver's own data-ready trigger: "<name>-dev<N>" (iio_trigger_alloc
    // in the adxl345/itg3200/hmc5843 drivers' probe, N = the device's number).
    const std::string own = name_ + "-dev" + dir_.substr(std::string("iio:device").size());
    const auto triggers = list_triggers(paths_);
    if (!set.empty()) {
      if (note) *note = name_ + " at " + dir_ + ": trigger " + set + " (as set)";
    } else if (std::find(triggers.begin(), triggers.end(), own) != triggers.end()) {
      IMULAB_TRY(write_text(current_trigger, own));
      if (note) *note = name_ + " at " + dir_ + ": trigger set to " + own + " (the device's own)";
    } else if (note) {
      *note = name_ + " at " + dir_ +
              ": no trigger set and none of its own: its buffer stays empty until --iio-trigger NAME names one "
              "(e.g. an hrtimer trigger made under /sys/kernel/config/iio/triggers)";
    }
  }
  if (::access(attr("current_timestamp_clock").c_str(), F_OK) == 0)
    IMULAB_TRY(write_text(attr("current_timestamp_clock"), "monotonic"));
  IMULAB_TRY(write_text(attr("buffer/length"), std::to_string(length_scans)));
  IMULAB_TRY(write_text(attr("buffer/enable"), "1"));
  std::string node = paths_.dev_root + "/" + dir_;
  fd_ = ::open(node.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) {
    int err = errno;
    (void)write_text(attr("buffer/enable"), "0");
    return file_error(ErrorKind::Io, node, "cannot open the IIO buffer", err);
  }
  pending_.clear();
  return {};
}

Status IioSensor::read_buffered(Clock& clock, std::vector<devices::SensorSample>& out) {
  if (fd_ < 0) return file_error(ErrorKind::InvalidArgument, paths_.dev_root + "/" + dir_, "buffer not started", 0);
  uint8_t buf[4096];
  for (;;) {
    ssize_t n = ::read(fd_, buf, sizeof buf);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno == EAGAIN) break;
      ++counters_.bus_errors;
      return file_error(ErrorKind::Io, paths_.dev_root + "/" + dir_, "cannot read the IIO buffer", errno);
    }
    if (n == 0) break;  // a FIFO with no writer, or the end of a regular file
    pending_.insert(pending_.end(), buf, buf + n);
  }
  Nanos read_time = clock.now();
  size_t used = 0;
  while (pending_.size() - used >= scan_bytes_) {
    const uint8_t* scan = pending_.data() + used;
    std::array<int64_t, 3> raw{};
    std::optional<Nanos> stamp;
    // layout_ is sorted by index; the axes are found by name, not position.
    for (const auto& e : layout_) {
      int64_t v = decode_element(scan + e.offset, e.type);
      if (e.channel == "in_timestamp") stamp = Nanos(v) + timestamp_offset_;
      else raw[static_cast<size_t>(e.channel.back() - 'x')] = v;
    }
    out.push_back(make_sample(stamp.value_or(read_time), raw, std::nullopt));
    used += scan_bytes_;
  }
  pending_.erase(pending_.begin(), pending_.begin() + static_cast<std::ptrdiff_t>(used));
  return {};
}

Status IioSensor::stop_buffer() {
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
  return write_text(attr("buffer/enable"), "0");
}

IioSensor* IioStick::find(devices::SensorId s) {
  for (auto& sensor : sensors)
    if (sensor.sensor() == s) return &sensor;
  return nullptr;
}

Result<IioStick> open_stick(const Paths& paths) {
  IMULAB_TRY_ASSIGN(std::vector<Found> found, list_devices(paths));
  IioStick stick;
  for (devices::SensorId s : devices::kAllSensors) {
    const SensorSpec& sp = spec(s);
    const Found* match = nullptr;
    for (const auto& f : found)
      if (std::find(sp.names.begin(), sp.names.end(), f.name) != sp.names.end()) {
        match = &f;
        break;
      }
    if (match == nullptr) {
      stick.notes.push_back(std::string(devices::sensor_name(s)) + ": no IIO device named " + sp.names.front() +
                            " under " + paths.sysfs_root);
      continue;
    }
    auto sensor = IioSensor::open(paths, *match, s);
    if (!sensor.ok()) {
      stick.notes.push_back(std::string(devices::sensor_name(s)) + ": " + sensor.error().to_string());
      continue;
    }
    stick.sensors.push_back(std::move(sensor).value());
  }
  if (stick.sensors.empty()) {
    std::string why;
    for (const auto& n : stick.notes) why += (why.empty() ? "" : "; ") + n;
    Error e = make_error(ErrorKind::Unsupported, "no sensor of the stick bound by a kernel IIO driver (" + why + ")");
    e.device = paths.sysfs_root;
    return e;
  }
  return stick;
}

}  // namespace imulab::iio
