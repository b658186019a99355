// The IIO backend against a constructed sysfs tree and character device in
// the kernel's layout (Documentation/ABI/testing/sysfs-bus-iio), filled from
// the emulated stick's chips as read by the i2c drivers: the backend must
// hand out the drivers' samples (raw counts exact, SI values equal to
// rounding, times from the scans' timestamps).
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "devices/stick/sensor_stick.hpp"
#include "iio/iio.hpp"
#include "iio_test_tree.hpp"
#include "sim/stick.hpp"

using namespace imulab;
using namespace imulab::iio::testing;
namespace fs = std::filesystem;
using devices::SensorId;

TEST(IioScanType, ParsesTheAbiForms) {
  auto a = iio::parse_scan_type("le:s16/16>>0");
  ASSERT_TRUE(a.ok());
  EXPECT_FALSE(a->big_endian);
  EXPECT_TRUE(a->is_signed);
  EXPECT_EQ(a->bits, 16u);
  EXPECT_EQ(a->storage_bits, 16u);
  EXPECT_EQ(a->shift, 0u);
  auto b = iio::parse_scan_type("be:u12/16>>4");
  ASSERT_TRUE(b.ok());
  EXPECT_TRUE(b->big_endian);
  EXPECT_FALSE(b->is_signed);
  EXPECT_EQ(b->bits, 12u);
  EXPECT_EQ(b->shift, 4u);
  auto c = iio::parse_scan_type("le:s16/16X3>>0");
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->repeat, 3u);
  EXPECT_EQ(c->bytes(), 6u);
  auto d = iio::parse_scan_type("le:s64/64");  // no shift: allowed by the ABI
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->bits, 64u);
  for (const char* bad : {"", "xx:s16/16>>0", "le:x16/16>>0", "le:s16>>0", "le:s16/12>>0", "le:s13/16>>4", "le:s16/16>>0 junk"}) {
    auto r = iio::parse_scan_type(bad);
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_EQ(r.error().kind, ErrorKind::Parse);
    EXPECT_NE(r.error().message.find(bad), std::string::npos) << r.error().message;
  }
}

TEST(IioScanType, DecodesEndiannessShiftAndSign) {
  // The ADXL345's 13-bit full-resolution -1 as the kernel would store a
  // left-justified be:s13/16>>3: 0xFFF8.
  const uint8_t be[2] = {0xFF, 0xF8};
  EXPECT_EQ(iio::decode_element(be, iio::parse_scan_type("be:s13/16>>3").value()), -1);
  const uint8_t le[2] = {0x34, 0x12};
  EXPECT_EQ(iio::decode_element(le, iio::parse_scan_type("le:s16/16>>0").value()), 0x1234);
  EXPECT_EQ(iio::decode_element(le, iio::parse_scan_type("be:u16/16>>0").value()), 0x3412);
  const uint8_t neg[2] = {0x00, 0x80};
  EXPECT_EQ(iio::decode_element(neg, iio::parse_scan_type("le:s16/16>>0").value()), -32768);
  EXPECT_EQ(iio::decode_element(neg, iio::parse_scan_type("le:u16/16>>0").value()), 32768);
  const uint8_t t[8] = {0x01, 0, 0, 0, 0, 0, 0, 0x80};
  EXPECT_EQ(iio::decode_element(t, iio::parse_scan_type("le:s64/64>>0").value()), INT64_MIN + 1);
}

TEST(IioScanType, LaysOutElementsAlignedToTheirSizeByIndex) {
  auto s16 = iio::parse_scan_type("le:s16/16>>0").value();
  auto s64 = iio::parse_scan_type("le:s64/64>>0").value();
  std::vector<iio::ScanElement> e = {{"in_timestamp", 3, s64, 0}, {"in_accel_z", 2, s16, 0},
                                     {"in_accel_x", 0, s16, 0}, {"in_accel_y", 1, s16, 0}};
  EXPECT_EQ(iio::layout_scan(e), 16u);  // 3 x 2 bytes, 2 of padding, 8 of timestamp
  EXPECT_EQ(e[0].channel, "in_accel_x");
  EXPECT_EQ(e[0].offset, 0u);
  EXPECT_EQ(e[2].offset, 4u);
  EXPECT_EQ(e[3].channel, "in_timestamp");
  EXPECT_EQ(e[3].offset, 8u);
  std::vector<iio::ScanElement> three = {{"a", 0, s16, 0}, {"b", 1, s16, 0}, {"c", 2, s16, 0}};
  EXPECT_EQ(iio::layout_scan(three), 6u);
}

TEST(IioBackend, OneShotGivesTheDriversSamplesForAllThreeChips) {
  Emulated em;
  Tree tree;
  // Device numbers in an order that is not the sensors': found by name.
  tree.device("iio:device2", "adxl345", "accel", em.accel_scale());
  tree.device("iio:device0", "hmc5883l", "magn", em.mag_scale_gauss());
  tree.device("iio:device1", "itg3200", "anglvel", em.gyro_scale());
  // ITG-3200 temperature: the kernel's itg3200 gives offset and scale so that
  // (raw + offset) * scale is m°C; 35 °C at raw -13200, 280 LSB/°C (PS §3.1).
  put(tree.dev("iio:device1") / "in_temp_offset", num(13200.0 + 35.0 * 280.0));
  put(tree.dev("iio:device1") / "in_temp_scale", num(1000.0 / 280.0));

  auto stick = iio::open_stick(tree.paths);
  ASSERT_TRUE(stick.ok()) << stick.error().to_string();
  ASSERT_EQ(stick->sensors.size(), 3u);
  EXPECT_TRUE(stick->notes.empty());
  EXPECT_EQ(stick->find(SensorId::Accel)->dir(), "iio:device2");
  EXPECT_EQ(stick->find(SensorId::Mag)->dir(), "iio:device0");
  EXPECT_NEAR(stick->find(SensorId::Mag)->scale_si(), em.drivers->hmc5883l()->microtesla_per_lsb(), 1e-15);

  VirtualClock iio_clock(Nanos(5'000'000'000));
  uint64_t expected_count = 0;
  for (int i = 0; i < 4; ++i) {
    auto truth = em.next();
    ASSERT_TRUE(truth.accel.sample && truth.mag.sample && truth.gyro.sample);
    tree.raw("iio:device2", "accel", truth.accel.sample->raw);
    tree.raw("iio:device0", "magn", truth.mag.sample->raw);
    tree.raw("iio:device1", "anglvel", truth.gyro.sample->gyro.raw);
    put(tree.dev("iio:device1") / "in_temp_raw", std::to_string(truth.gyro.sample->temperature_raw));
    iio_clock.spend(Nanos(1000));

    auto a = stick->find(SensorId::Accel)->read_oneshot(iio_clock);
    auto m = stick->find(SensorId::Mag)->read_oneshot(iio_clock);
    auto g = stick->find(SensorId::Gyro)->read_oneshot(iio_clock);
    ASSERT_TRUE(a.ok() && m.ok() && g.ok());
    EXPECT_EQ(a->sensor, SensorId::Accel);
    expect_same(a->sample, *truth.accel.sample);
    expect_same(m->sample, *truth.mag.sample);
    expect_same(g->sample, truth.gyro.sample->gyro);
    ASSERT_TRUE(g->temperature_c.has_value());
    EXPECT_NEAR(*g->temperature_c, truth.gyro.sample->temperature_c, 1e-9);
    EXPECT_FALSE(a->temperature_c.has_value());
    EXPECT_EQ(a->sample.t, iio_clock.now());  // stamped when read, as the i2c drivers do
    EXPECT_EQ(a->sequence, expected_count);
    ++expected_count;
    EXPECT_EQ(a->sample.counters.samples, expected_count);
  }
}

TEST(IioBackend, BufferedScansFromARegularFileCarryTheirTimestamps) {
  Emulated em;
  Tree tree;
  tree.device("iio:device0", "adxl345", "accel", em.accel_scale());
  auto stick = iio::open_stick(tree.paths);
  ASSERT_TRUE(stick.ok()) << stick.error().to_string();
  EXPECT_EQ(stick->sensors.size(), 1u);
  EXPECT_EQ(stick->notes.size(), 2u);  // magnetometer and gyroscope left out, saying why
  iio::IioSensor& accel = *stick->find(SensorId::Accel);
  ASSERT_TRUE(accel.start_buffer(64).ok());
  // What the backend configured, in the files the kernel reads.
  EXPECT_EQ(get(tree.dev("iio:device0") / "buffer/enable"), "1");
  EXPECT_EQ(get(tree.dev("iio:device0") / "buffer/length"), "64");
  EXPECT_EQ(get(tree.dev("iio:device0") / "scan_elements/in_accel_y_en"), "1");
  EXPECT_EQ(get(tree.dev("iio:device0") / "scan_elements/in_timestamp_en"), "1");
  EXPECT_EQ(get(tree.dev("iio:device0") / "current_timestamp_clock"), "monotonic");
  EXPECT_EQ(accel.scan_bytes(), 16u);

  std::vector<devices::VectorSample> truth;
  std::vector<uint8_t> bytes;
  for (int i = 0; i < 5; ++i) {
    auto r = em.next();
    truth.push_back(*r.accel.sample);
    append_scan_le(bytes, r.accel.sample->raw, r.accel.sample->t.count());
  }
  const std::string node = tree.paths.dev_root + "/iio:device0";
  // Two scans and half of the third: the half is kept for the next read.
  append_file(node, bytes.data(), 40);
  VirtualClock clock;
  std::vector<devices::SensorSample> got;
  ASSERT_TRUE(accel.read_buffered(clock, got).ok());
  EXPECT_EQ(got.size(), 2u);
  append_file(node, bytes.data() + 40, bytes.size() - 40);
  ASSERT_TRUE(accel.read_buffered(clock, got).ok());
  ASSERT_EQ(got.size(), 5u);
  for (size_t i = 0; i < 5; ++i) {
    expect_same(got[i].sample, truth[i]);
    EXPECT_EQ(got[i].sample.t, truth[i].t);  // the scan's own timestamp, not the read time
    EXPECT_EQ(got[i].sequence, i);
  }
  ASSERT_TRUE(accel.stop_buffer().ok());
  EXPECT_EQ(get(tree.dev("iio:device0") / "buffer/enable"), "0");
}

TEST(IioBackend, BufferedScansThroughAFifoWithAnotherLayoutAndNoTimestamp) {
  Emulated em;
  Tree tree;
  // Big-endian, left-justified 13 bits, z first: the backend must follow
  // the _type and _index files, not assume the order.
  tree.device("iio:device3", "itg3200", "anglvel", em.gyro_scale(), {"be:s16/16>>0", "be:s16/16>>0", "be:s16/16>>0"},
              {2, 0, 1}, false);
  const std::string node = tree.paths.dev_root + "/iio:device3";
  fs::remove(node);
  ASSERT_EQ(::mkfifo(node.c_str(), 0600), 0) << std::strerror(errno);
  auto stick = iio::open_stick(tree.paths);
  ASSERT_TRUE(stick.ok()) << stick.error().to_string();
  iio::IioSensor& gyro = *stick->find(SensorId::Gyro);
  ASSERT_TRUE(gyro.start_buffer(16).ok());
  EXPECT_EQ(gyro.scan_bytes(), 6u);
  int writer = ::open(node.c_str(), O_WRONLY | O_NONBLOCK);
  ASSERT_GE(writer, 0) << std::strerror(errno);

  VirtualClock clock(Nanos(42'000));
  std::vector<devices::SensorSample> got;
  std::vector<devices::VectorSample> truth;
  for (int i = 0; i < 3; ++i) {
    auto r = em.next();
    truth.push_back(r.gyro.sample->gyro);
    const auto& raw = r.gyro.sample->gyro.raw;
    // index 0 = y, 1 = z, 2 = x
    std::array<int16_t, 3> order = {raw[1], raw[2], raw[0]};
    uint8_t scan[6];
    for (int k = 0; k < 3; ++k) {
      scan[2 * k] = static_cast<uint8_t>(static_cast<uint16_t>(order[k]) >> 8);
      scan[2 * k + 1] = static_cast<uint8_t>(static_cast<uint16_t>(order[k]) & 0xFF);
    }
    ASSERT_EQ(::write(writer, scan, 6), 6);
    ASSERT_TRUE(gyro.read_buffered(clock, got).ok());
    ASSERT_EQ(got.size(), static_cast<size_t>(i + 1));
    expect_same(got.back().sample, truth.back());
    EXPECT_EQ(got.back().sample.t, clock.now());  // no timestamp element: stamped when read
    clock.spend(Nanos(8'000'000));
  }
  ::close(writer);
  EXPECT_TRUE(gyro.stop_buffer().ok());
}

TEST(IioBackend, ErrorsNameTheFileAndTheErrno) {
  Tree tree;
  auto none = iio::open_stick(tree.paths);
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.error().device, tree.paths.sysfs_root);
  EXPECT_NE(none.error().message.find("adxl345"), std::string::npos) << none.error().message;

  iio::Paths missing{tree.paths.sysfs_root + "/nope", tree.paths.dev_root};
  auto gone = iio::open_stick(missing);
  ASSERT_FALSE(gone.ok());
  EXPECT_EQ(gone.error().errno_value, ENOENT);
  EXPECT_EQ(gone.error().device, missing.sysfs_root);

  tree.device("iio:device0", "adxl345", "accel", 0.0383);
  fs::remove(tree.dev("iio:device0") / "in_accel_y_raw");
  auto stick = iio::open_stick(tree.paths);
  ASSERT_TRUE(stick.ok());
  VirtualClock clock;
  auto r = stick->find(SensorId::Accel)->read_oneshot(clock);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().errno_value, ENOENT);
  EXPECT_EQ(r.error().device, (tree.dev("iio:device0") / "in_accel_y_raw").string());
  EXPECT_NE(r.error().to_string().find("in_accel_y_raw"), std::string::npos);

  // A scale that is not a number: a Parse error naming the file, and the
  // chip left out with that note.
  put(tree.dev("iio:device0") / "in_accel_scale", "fast");
  auto bad = iio::open_stick(tree.paths);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("in_accel_scale: parse error"), std::string::npos) << bad.error().message;
  EXPECT_NE(bad.error().message.find("'fast'"), std::string::npos) << bad.error().message;

  // The character device missing: start_buffer says which node, with ENOENT,
  // and leaves the buffer disabled.
  put(tree.dev("iio:device0") / "in_accel_scale", "0.0383");
  fs::remove(fs::path(tree.paths.dev_root) / "iio:device0");
  auto s2 = iio::open_stick(tree.paths);
  ASSERT_TRUE(s2.ok());
  auto started = s2->find(SensorId::Accel)->start_buffer(8);
  ASSERT_FALSE(started.ok());
  EXPECT_EQ(started.error().errno_value, ENOENT);
  EXPECT_EQ(started.error().device, tree.paths.dev_root + "/iio:device0");
  EXPECT_EQ(get(tree.dev("iio:device0") / "buffer/enable"), "0");
}

TEST(IioBackend, MagnetometerOverflowIsFlaggedAsTheI2cDriverDoes) {
  Tree tree;
  tree.device("iio:device0", "hmc5883l", "magn", 1.0 / 1090.0);
  tree.raw("iio:device0", "magn", {100, -4096, 200});
  auto stick = iio::open_stick(tree.paths);
  ASSERT_TRUE(stick.ok());
  VirtualClock clock;
  auto m = stick->find(SensorId::Mag)->read_oneshot(clock);
  ASSERT_TRUE(m.ok());
  EXPECT_TRUE(m->sample.flags & devices::kOverflow);
  EXPECT_TRUE(m->sample.flags & devices::kSaturatedY);
  EXPECT_TRUE(std::isnan(m->sample.value[1]));
  EXPECT_NEAR(m->sample.value[0], 100.0 * 100.0 / 1090.0, 1e-12);  // gauss -> µT
  EXPECT_EQ(m->sample.counters.overflows, 1u);
}

// Buffered mode needs a trigger for drivers that fill their buffer from one
// (hmc5843's triggered buffer, itg3200's data-ready): the device's own,
// "<name>-dev<N>", is set when current_trigger is empty; a given one is
// written as given; a set one is kept; each said in the note.
TEST(IioBackend, BufferedModeSetsTheDevicesOwnTriggerOrTheOneGiven) {
  Tree tree;
  tree.device("iio:device1", "itg3200", "anglvel", 0.0012);
  put(tree.dev("iio:device1") / "trigger/current_trigger", "");
  put(fs::path(tree.paths.sysfs_root) / "trigger0/name", "itg3200-dev1");
  put(fs::path(tree.paths.sysfs_root) / "trigger1/name", "hrtimer-5ms");
  auto stick = iio::open_stick(tree.paths);
  ASSERT_TRUE(stick.ok()) << stick.error().to_string();
  iio::IioSensor& gyro = *stick->find(SensorId::Gyro);
  EXPECT_EQ(iio::list_triggers(tree.paths), (std::vector<std::string>{"hrtimer-5ms", "itg3200-dev1"}));

  std::string note;
  ASSERT_TRUE(gyro.start_buffer(16, std::nullopt, &note).ok());
  EXPECT_EQ(get(tree.dev("iio:device1") / "trigger/current_trigger"), "itg3200-dev1");
  EXPECT_NE(note.find("trigger set to itg3200-dev1 (the device's own)"), std::string::npos) << note;
  ASSERT_TRUE(gyro.stop_buffer().ok());

  // Already set (by the user, or a previous run): kept.
  ASSERT_TRUE(gyro.start_buffer(16, std::nullopt, &note).ok());
  EXPECT_EQ(get(tree.dev("iio:device1") / "trigger/current_trigger"), "itg3200-dev1");
  EXPECT_NE(note.find("(as set)"), std::string::npos) << note;
  ASSERT_TRUE(gyro.stop_buffer().ok());

  ASSERT_TRUE(gyro.start_buffer(16, std::string("hrtimer-5ms"), &note).ok());
  EXPECT_EQ(get(tree.dev("iio:device1") / "trigger/current_trigger"), "hrtimer-5ms");
  EXPECT_NE(note.find("trigger set to hrtimer-5ms"), std::string::npos) << note;
  ASSERT_TRUE(gyro.stop_buffer().ok());

  // Empty and no trigger of its own: left empty, and the note says the buffer will stay empty.
  put(tree.dev("iio:device1") / "trigger/current_trigger", "");
  fs::remove_all(fs::path(tree.paths.sysfs_root) / "trigger0");
  ASSERT_TRUE(gyro.start_buffer(16, std::nullopt, &note).ok());
  EXPECT_EQ(get(tree.dev("iio:device1") / "trigger/current_trigger"), "");
  EXPECT_NE(note.find("--iio-trigger"), std::string::npos) << note;
  ASSERT_TRUE(gyro.stop_buffer().ok());

  // A device without current_trigger fills its buffer itself: a given trigger is an error naming the file.
  tree.device("iio:device0", "adxl345", "accel", 0.0383);
  auto stick2 = iio::open_stick(tree.paths);
  ASSERT_TRUE(stick2.ok());
  iio::IioSensor& accel = *stick2->find(SensorId::Accel);
  ASSERT_TRUE(accel.start_buffer(16, std::nullopt, &note).ok());
  EXPECT_NE(note.find("no trigger/current_trigger"), std::string::npos) << note;
  ASSERT_TRUE(accel.stop_buffer().ok());
  auto refused = accel.start_buffer(16, std::string("hrtimer-5ms"), &note);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().device.find("trigger/current_trigger"), std::string::npos);
}

TEST(IioBackend, TheI2cAddressComesFromTheParentClientDirectory) {
  Tree tree;
  // sysfs: /sys/bus/iio/devices/iio:device0 -> ../../../devices/.../i2c-1/1-0053/iio:device0
  const fs::path real = tree.root / "devices/platform/soc/fe804000.i2c/i2c-1/1-0053/iio:device0";
  fs::create_directories(real);
  fs::create_directory_symlink(real, fs::path(tree.paths.sysfs_root) / "iio:device0");
  EXPECT_EQ(iio::i2c_address(tree.paths, "iio:device0"), std::optional<uint16_t>(0x53));
  tree.device("iio:device1", "itg3200", "anglvel", 0.0012);  // a plain directory: no client above
  EXPECT_EQ(iio::i2c_address(tree.paths, "iio:device1"), std::nullopt);
}
