// End-to-end: imulab record / run --bus iio on a constructed sysfs tree
// whose device nodes (regular files, and a FIFO) hold the buffered scans of the emulated stick as the
// i2c drivers read it (the truth): the recording must hold those samples
// (raw counts and times exact, SI values to rounding), say in its header
// that the kernel's drivers were the source, and go through the same
// processing as any recording (replay prints what record --angles-out did).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "iio_test_tree.hpp"
#include "record/reader.hpp"
#include "run_command.hpp"

using namespace imulab;
using namespace imulab::iio::testing;
using devices::SensorId;
using imulab::testing::imulab_binary;
using imulab::testing::run_command;
namespace fs = std::filesystem;

namespace {

std::string extra(const record::Header& h, const std::string& key) {
  for (const auto& [k, v] : h.extra)
    if (k == key) return v;
  return "<absent>";
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The three chips in the kernel's layout, scans in regular files standing in
// for /dev/iio:deviceN, filled with `n` readings of the emulated stick.
struct Filled {
  Emulated em;
  Tree tree;
  std::vector<devices::VectorSample> accel, mag, gyro;
  int fifo_fd = -1;  // the gyroscope's node as a FIFO: this end held open while the recorder reads
  ~Filled() {
    if (fifo_fd >= 0) ::close(fifo_fd);
  }
  explicit Filled(int n, bool gyro_fifo = false) {
    tree.device("iio:device0", "adxl345", "accel", em.accel_scale());
    tree.device("iio:device1", "itg3200", "anglvel", em.gyro_scale());
    tree.device("iio:device2", "hmc5883l", "magn", em.mag_scale_gauss());
    put(tree.dev("iio:device1") / "sampling_frequency", "125");
    put(tree.dev("iio:device2") / "sampling_frequency", "15");
    // The itg3200 fills its buffer from its own data-ready trigger.
    put(tree.dev("iio:device1") / "trigger/current_trigger", "");
    put(fs::path(tree.paths.sysfs_root) / "trigger0/name", "itg3200-dev1");
    std::vector<uint8_t> a, g, m;
    for (int i = 0; i < n; ++i) {
      auto r = em.next();
      accel.push_back(*r.accel.sample);
      mag.push_back(*r.mag.sample);
      gyro.push_back(r.gyro.sample->gyro);
      append_scan_le(a, accel.back().raw, accel.back().t.count());
      append_scan_le(m, mag.back().raw, mag.back().t.count());
      append_scan_le(g, gyro.back().raw, gyro.back().t.count());
    }
    append_file(tree.paths.dev_root + "/iio:device0", a.data(), a.size());
    if (gyro_fifo) {
      // A character device delivers scans as they come and never ends: a FIFO
      // that this process keeps open (O_RDWR: no reader needed yet), so the
      // recorder reads the scans, then EAGAIN rather than end of file.
      const std::string node = tree.paths.dev_root + "/iio:device1";
      fs::remove(node);
      if (::mkfifo(node.c_str(), 0600) != 0) throw std::runtime_error("mkfifo " + node);
      fifo_fd = ::open(node.c_str(), O_RDWR | O_NONBLOCK);
      if (fifo_fd < 0 || ::write(fifo_fd, g.data(), g.size()) != static_cast<ssize_t>(g.size()))
        throw std::runtime_error("cannot fill the FIFO " + node);
    } else {
      append_file(tree.paths.dev_root + "/iio:device1", g.data(), g.size());
    }
    append_file(tree.paths.dev_root + "/iio:device2", m.data(), m.size());
  }
  std::vector<std::string> args() const {
    return {"--bus", "iio", "--iio-sysfs", tree.paths.sysfs_root, "--iio-dev", tree.paths.dev_root};
  }
};

void expect_samples(const std::vector<record::SampleRecord>& got, const std::vector<devices::VectorSample>& truth,
                    const char* what) {
  ASSERT_EQ(got.size(), truth.size()) << what;
  for (size_t i = 0; i < got.size(); ++i) {
    SCOPED_TRACE(std::string(what) + " sample " + std::to_string(i));
    EXPECT_EQ(got[i].sample.t, truth[i].t);  // the scan's kernel time stamp
    expect_same(got[i].sample, truth[i]);
  }
}

}  // namespace

TEST(IioRecord, BufferedRecordingHoldsTheSamplesThatFilledTheDevicesAndReplaysThroughTheSameProcessing) {
  Filled f(30, /*gyro_fifo=*/true);
  const std::string out = f.tree.root.string() + "/iio.imrec";
  const std::string live = f.tree.root.string() + "/live.jsonl";
  std::vector<std::string> argv{imulab_binary(), "record", "-o", out, "--duration", "0.5", "--iio-buffered",
                                "--angles-out", live, "--display", "0", "--declination", "1.5"};
  for (const auto& a : f.args()) argv.push_back(a);
  auto r = run_command(argv);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("trigger set to itg3200-dev1 (the device's own)"), std::string::npos) << r.err;
  EXPECT_EQ(get(f.tree.dev("iio:device1") / "trigger/current_trigger"), "itg3200-dev1");
  EXPECT_NE(r.err.find("accelerometer: 30 samples, 0 dropped, 0 errors"), std::string::npos) << r.err;
  EXPECT_EQ(get(f.tree.dev("iio:device0") / "buffer/enable"), "0");  // stopped at the end

  auto rec = record::RecordingReader::open(out);
  ASSERT_TRUE(rec.ok());
  EXPECT_TRUE(rec->recovery().complete()) << rec->recovery().to_string();
  const record::Header& h = rec->header();
  EXPECT_FALSE(h.emulated);
  EXPECT_EQ(extra(h, "source"), "iio");
  EXPECT_EQ(extra(h, "iio_mode"), "buffered");
  ASSERT_EQ(h.chips.size(), 3u);
  const record::ChipInfo* gyro = h.chip(SensorId::Gyro);
  ASSERT_NE(gyro, nullptr);
  EXPECT_EQ(gyro->part, "ITG-3200");
  EXPECT_EQ(gyro->bus, "iio:" + f.tree.paths.sysfs_root + "/iio:device1");
  EXPECT_EQ(gyro->output_rate_hz, 125.0);
  EXPECT_NEAR(gyro->lsb_per_unit[0], 1.0 / f.em.gyro_scale(), 1e-9);
  EXPECT_EQ(h.chip(SensorId::Mag)->part, "HMC5883L");
  expect_samples(rec->samples(SensorId::Accel), f.accel, "accelerometer");
  expect_samples(rec->samples(SensorId::Mag), f.mag, "magnetometer");
  expect_samples(rec->samples(SensorId::Gyro), f.gyro, "gyroscope");

  // The same downstream processing: replay of the file prints what the live run computed.
  auto replay = run_command({imulab_binary(), "replay", out, "--json", "--display", "0", "--declination", "1.5"});
  ASSERT_EQ(replay.exit_code, 0) << replay.err;
  EXPECT_EQ(replay.out, slurp(live));
  EXPECT_GT(std::count(replay.out.begin(), replay.out.end(), '\n'), 80);
}

TEST(IioRecord, RunShowsTheBufferedSamplesAndOneShotReadsEachChipAtItsRate) {
  Filled f(10);
  std::vector<std::string> argv{imulab_binary(), "run", "--duration", "0.3", "--iio-buffered", "--json", "--display",
                                "0"};
  for (const auto& a : f.args()) argv.push_back(a);
  auto r = run_command(argv);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("gyroscope: 10 samples, 0 dropped, 0 errors"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 30);  // a line per sample

  // One-shot: the _raw files read when due at each sampling_frequency.
  Tree tree;
  Emulated em;
  tree.device("iio:device0", "adxl345", "accel", em.accel_scale());
  tree.raw("iio:device0", "accel", {12, -34, 256});
  const std::string out = tree.root.string() + "/oneshot.imrec";
  auto o = run_command({imulab_binary(), "record", "-o", out, "--duration", "0.3", "--bus", "iio", "--iio-sysfs",
                        tree.paths.sysfs_root, "--iio-dev", tree.paths.dev_root});
  ASSERT_EQ(o.exit_code, 0) << o.err;
  auto rec = record::RecordingReader::open(out);
  ASSERT_TRUE(rec.ok());
  EXPECT_EQ(extra(rec->header(), "iio_mode"), "one-shot");
  const auto samples = rec->samples(SensorId::Accel);
  // 100 Hz for 0.3 s: at most 31 reads; a loaded machine may miss some.
  EXPECT_GE(samples.size(), 5u);
  EXPECT_LE(samples.size(), 31u);
  for (const auto& s : samples) {
    EXPECT_EQ(s.sample.raw, (std::array<int16_t, 3>{12, -34, 256}));
    EXPECT_NEAR(s.sample.value.z(), 256 * em.accel_scale(), 1e-12);
  }

  // The i2c loop's options are refused with iio, and the iio options without it.
  auto thesis = run_command({imulab_binary(), "record", "-o", tree.root.string() + "/x.imrec", "--thesis-loop",
                             "--bus", "iio", "--iio-sysfs", tree.paths.sysfs_root});
  EXPECT_EQ(thesis.exit_code, 2) << thesis.err;
  EXPECT_NE(thesis.err.find("--thesis-loop"), std::string::npos) << thesis.err;
  auto stray = run_command({imulab_binary(), "run", "--bus", "sim", "--iio-buffered", "--duration", "1"});
  EXPECT_EQ(stray.exit_code, 2) << stray.err;
  EXPECT_NE(stray.err.find("--iio-buffered"), std::string::npos) << stray.err;
}

// angles --bus iio: ideal emulated chips at roll 20°, pitch -35°, their
// counts in the _raw files: the product method's roll and pitch are the
// emulated attitude, to the ADXL345's half LSB, and the tilt-compensated
// heading the emulated one (as Angles in tests/app).
TEST(IioRecord, AnglesReadsTheSysfsFilesThroughTheSameProcessing) {
  VirtualClock clock;
  sim::StickConfig config;
  config.errors.ideal = true;
  config.roll_deg = 20;
  config.pitch_deg = -35;
  config.yaw_deg = 123;
  sim::EmulatedStick emulated(config, clock);
  auto report = devices::probe_sensor_stick(emulated.bus());
  std::vector<std::string> notes;
  devices::StickConfig no_offsets;  // the thesis's OFSX..Z would tilt an ideal chip's counts
  no_offsets.accel.offsets = {0, 0, 0};
  auto drivers = devices::SensorStick::open(emulated.bus(), clock, report, no_offsets, notes);
  ASSERT_TRUE(drivers.ok());
  ASSERT_TRUE((*drivers)->wait_for_first_samples(Nanos(2'000'000'000)).ok());
  clock.sleep_for(Nanos(400'000'000));
  std::vector<Error> errors;
  const auto r = (*drivers)->poll(errors);
  ASSERT_TRUE(errors.empty());
  ASSERT_TRUE(r.accel.sample && r.mag.sample && r.gyro.sample);

  Tree tree;
  tree.device("iio:device0", "adxl345", "accel", (*drivers)->accel()->mps2_per_lsb());
  tree.device("iio:device1", "hmc5883l", "magn", (*drivers)->hmc5883l()->microtesla_per_lsb() / 100.0);
  tree.device("iio:device2", "itg3200", "anglvel", devices::itg3200::Itg3200::rad_s_per_lsb());
  tree.raw("iio:device0", "accel", r.accel.sample->raw);
  tree.raw("iio:device1", "magn", r.mag.sample->raw);
  tree.raw("iio:device2", "anglvel", r.gyro.sample->gyro.raw);
  auto a = run_command({imulab_binary(), "angles", "--bus", "iio", "--iio-sysfs", tree.paths.sysfs_root, "--iio-dev",
                        tree.paths.dev_root, "--json", "--count", "5", "--period", "0.02", "--declination", "1.22"});
  ASSERT_EQ(a.exit_code, 0) << a.err;
  EXPECT_NE(a.err.find("the kernel's IIO drivers under " + tree.paths.sysfs_root), std::string::npos) << a.err;
  std::vector<std::string> lines;
  std::istringstream in(a.out);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  ASSERT_EQ(lines.size(), 5u) << a.out;
  const auto last = nlohmann::json::parse(lines.back());
  EXPECT_NEAR(last["roll_deg"].get<double>(), 20.0, 0.3);
  EXPECT_NEAR(last["pitch_deg"].get<double>(), -35.0, 0.3);
  // WMM2025's +1.22° at the emulated site (tests/app Angles): the true heading.
  EXPECT_NEAR(last["heading_deg"].get<double>(), 123.0, 0.5);
}
