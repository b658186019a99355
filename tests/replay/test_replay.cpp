// Replay through the drivers (issue 3): sessions recorded on the emulated
// stick as `imulab record` records them, with both schedules, come back from
// replay::reacquire with the same raw counts, bit-identical SI values, flags
// and temperatures, per sensor in the same order, none missing or extra. The
// recorded samples are the truth.
//
// Time bound. The recording's loop ran cycles on a fixed phase; a sample
// read without the FIFO is served from the start of the cycle that read it
// (its phase estimated from the first read, 1 ms before it), FIFO entries at
// their back-dated stamps, and the replaying loop starts on the same phase.
// With the recording's schedule it then repeats the recording's polls: every
// sample comes back within one output period of its recorded time (tested
// everywhere), for the thesis's loop all at one constant offset, under 2 ms
// (the first read's time in its cycle less 1 ms; a magnetometer read with
// its re-check takes 2.0 ms), and multi-rate nearly all at one offset.
#include <gtest/gtest.h>

#include <filesystem>
#include <limits>

#include "devices/itg3200/registers.hpp"
#include "record/reader.hpp"
#include "record/writer.hpp"
#include "replay/replay_bus.hpp"
#include "replay_test_support.hpp"

using namespace imulab;
using namespace imulab::replay;
using namespace imulab::replay::testing;
using runtime::Schedule;

namespace {

constexpr Schedule kSchedules[] = {Schedule::WhenDue, Schedule::EveryCycle};

Nanos output_period(const record::Header& h, SensorId s) {
  auto setup = driver_setup(h);
  EXPECT_TRUE(setup.ok());
  return setup ? setup->output_period[devices::sensor_index(s)] : Nanos(0);
}

// How far each re-acquired sample is from its recorded time, by sensor:
// offset -> number of samples.
using Offsets = std::map<SensorId, std::map<Nanos, size_t>>;

// The replay of `rec` must give back its samples (see the file comment for the time bound).
Reacquired expect_replayed(const Session& rec, Schedule schedule, const std::string& context,
                           Offsets* offsets = nullptr) {
  auto r = reacquire(rec.header, rec.samples);
  EXPECT_TRUE(r.ok()) << context << ": " << r.error().to_string();
  if (!r) return {};
  for (const auto& n : r->notes) ADD_FAILURE() << context << ": unexpected note: " << n;
  const auto worst = expect_same_samples(r->samples, rec.samples,
                                         [&](SensorId s) { return output_period(rec.header, s); }, context);
  Offsets local;
  Offsets& by_sensor = offsets != nullptr ? *offsets : local;
  for (SensorId s : devices::kAllSensors) {
    const auto got = of(r->samples, s), want = of(rec.samples, s);
    for (size_t i = 0; i < std::min(got.size(), want.size()); ++i) ++by_sensor[s][got[i].sample.t - want[i].sample.t];
    std::printf("%s: %s %zu samples, worst |dt| %.3f ms\n", context.c_str(), devices::sensor_name(s), want.size(),
                to_seconds(worst.at(s)) * 1e3);
  }
  if (schedule == Schedule::EveryCycle) {
    std::map<Nanos, size_t> all;
    for (const auto& [s, h] : by_sensor)
      for (const auto& [d, n] : h) all[d] += n;
    EXPECT_LE(all.size(), 1u) << context << ": more than one offset from the recorded times";
    for (const auto& [d, n] : all) {
      EXPECT_GE(d, Nanos(0)) << context;
      EXPECT_LT(d, Nanos(2'000'000)) << context;
    }
  }
  // The counters are the replay's own acquisition's: what it pushed.
  for (SensorId s : devices::kAllSensors)
    EXPECT_EQ(r->counters[s].samples, of(rec.samples, s).size()) << context << ": " << devices::sensor_name(s);
  return std::move(r).value();
}

size_t count_flag(const std::vector<devices::SensorSample>& v, SensorId s, uint32_t flags) {
  size_t n = 0;
  for (const auto& r : v) n += r.sensor == s && (r.sample.flags & flags) != 0;
  return n;
}

}  // namespace

TEST(Replay, BothSchedulesGiveBackEverySampleOfTheFullStick) {
  for (Schedule schedule : kSchedules) {
    const Session rec = record_session(sim::StickConfig{}, schedule, from_seconds(10.0));
    ASSERT_EQ(rec.header.chips.size(), 3u);
    // Non-vacuous: every sensor recorded at its rate (100 / 125 / 3 Hz, or 10 per second in the thesis's loop).
    const bool thesis = schedule == Schedule::EveryCycle;
    EXPECT_NEAR(double(of(rec.samples, SensorId::Accel).size()), thesis ? 100 : 1000, 2);
    EXPECT_NEAR(double(of(rec.samples, SensorId::Gyro).size()), thesis ? 100 : 1250, 2);
    EXPECT_NEAR(double(of(rec.samples, SensorId::Mag).size()), 30, 1);
    Offsets offsets;
    const Reacquired r = expect_replayed(rec, schedule, schedule_name(schedule), &offsets);
    // Multi-rate too repeats the recording's polls: at most one sample of
    // each sensor (the first cycle's, the last FIFO drain's) off the common offset.
    for (const auto& [s, h] : offsets) {
      size_t most = 0, total = 0;
      for (const auto& [d, n] : h) most = std::max(most, n), total += n;
      EXPECT_GE(most + 1, total) << schedule_name(schedule) << ": " << devices::sensor_name(s);
    }
    // Not only per sensor: the whole sequence interleaves as recorded.
    ASSERT_EQ(r.samples.size(), rec.samples.size());
    for (size_t i = 0; i < rec.samples.size(); ++i) ASSERT_EQ(r.samples[i].sensor, rec.samples[i].sensor) << i;
  }
}

TEST(Replay, WhatAReplayReadsBackIsAReplayableRecordingItself) {
  // Each multi-rate replay reads about a millisecond later than the loop
  // before it (see the file comment); three generations stay inside the bound.
  const Session rec = record_session(sim::StickConfig{}, Schedule::WhenDue, from_seconds(3.0));
  Session gen = rec;
  for (int g = 1; g <= 3; ++g) {
    const std::string context = "generation " + std::to_string(g);
    gen.samples = expect_replayed(gen, Schedule::WhenDue, context).samples;
    expect_same_samples(gen.samples, rec.samples, [&](SensorId s) { return output_period(rec.header, s); }, context);
  }
}

TEST(Replay, SaturatedSamplesAndHmc5883lOverflowSurvive) {
  sim::StickConfig sc;
  sc.errors.vibration_mps2 = 15.0;                     // ±2 g (the thesis's range) is exceeded now and then
  sc.errors.hard_iron_uT = Vec3(200.0, 0.0, 0.0);      // X beyond ±0.88 Ga (2048 / 1370 LSB/Ga): -4096
  sc.errors.gyro_bias_dps = Vec3(2400.0, 0.0, 0.0);    // beyond the 16-bit output (2279 °/s): clipped
  for (Schedule schedule : kSchedules) {
    const Session rec = record_session(sc, schedule, from_seconds(5.0));
    const std::string context = std::string("saturated, ") + schedule_name(schedule);
    EXPECT_GT(count_flag(rec.samples, SensorId::Accel, devices::kSaturatedX | devices::kSaturatedY | devices::kSaturatedZ), 0u);
    EXPECT_EQ(count_flag(rec.samples, SensorId::Mag, devices::kOverflow), of(rec.samples, SensorId::Mag).size());
    EXPECT_EQ(count_flag(rec.samples, SensorId::Gyro, devices::kSaturatedX), of(rec.samples, SensorId::Gyro).size());
    const Reacquired r = expect_replayed(rec, schedule, context);
    for (const auto& m : of(r.samples, SensorId::Mag)) {
      EXPECT_EQ(m.sample.raw[0], devices::hmc5883l::kOverflowValue);
      EXPECT_TRUE(std::isnan(m.sample.value.x()));
    }
  }
}

TEST(Replay, AMagnetometerOnlyRecording) {
  sim::StickConfig sc;
  sc.accel_present = false;
  sc.gyro_present = false;
  for (Schedule schedule : kSchedules) {
    const Session rec = record_session(sc, schedule, from_seconds(5.0));
    ASSERT_EQ(rec.header.chips.size(), 1u);
    EXPECT_NEAR(double(rec.samples.size()), 15, 1);
    expect_replayed(rec, schedule, std::string("magnetometer only, ") + schedule_name(schedule));
  }
}

TEST(Replay, AQmc5883lRecording) {
  sim::StickConfig sc;
  sc.magnetometer = sim::MagnetometerPart::Qmc5883l;
  for (Schedule schedule : kSchedules) {
    const Session rec = record_session(sc, schedule, from_seconds(3.0));
    ASSERT_NE(rec.header.chip(SensorId::Mag), nullptr);
    EXPECT_EQ(rec.header.chip(SensorId::Mag)->part, "QMC5883L");
    EXPECT_NEAR(double(of(rec.samples, SensorId::Mag).size()), 30, 1);  // 10 Hz
    expect_replayed(rec, schedule, std::string("QMC5883L, ") + schedule_name(schedule));
  }
}

TEST(Replay, OtherDriverConfigurationsComeBackToo) {
  // Full resolution ±16 g at 200 Hz with other offsets, the HMC5883L at
  // 15 Hz and gain 5, the gyroscope at 100 Hz: the snapshot carries them.
  devices::StickConfig d;
  d.accel.range = devices::adxl345::Range::G16;
  d.accel.full_resolution = true;
  d.accel.rate = devices::adxl345::Rate::Hz200;
  d.accel.offsets = {1, -2, 3};
  d.hmc5883l.rate = devices::hmc5883l::OutputRate::k15Hz;
  d.hmc5883l.gain = devices::hmc5883l::Gain::k4_7Ga;
  d.gyro.sample_rate_divider = 9;
  const Session rec = record_session(sim::StickConfig{}, Schedule::WhenDue, from_seconds(2.0), d);
  EXPECT_NEAR(double(of(rec.samples, SensorId::Accel).size()), 400, 2);
  expect_replayed(rec, Schedule::WhenDue, "other configuration");
}

TEST(Replay, ATruncatedRecordingReplaysWhatItHas) {
  const Session rec = record_session(sim::StickConfig{}, Schedule::WhenDue, from_seconds(4.0));
  const std::string dir = std::filesystem::temp_directory_path() / ("imulab-replay-test-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/cut.imrec";
  record::WriterOptions wo;
  wo.max_samples_per_block = 64;
  wo.overwrite = true;
  auto w = record::RecordingWriter::create(path, rec.header, wo);
  ASSERT_TRUE(w.ok()) << w.error().to_string();
  for (const auto& s : rec.samples) ASSERT_TRUE((*w)->append(s).ok());
  ASSERT_TRUE((*w)->close().ok());
  std::filesystem::resize_file(path, std::filesystem::file_size(path) * 3 / 5);  // cut mid-block

  auto reader = record::RecordingReader::open(path);
  std::filesystem::remove_all(dir);
  ASSERT_TRUE(reader.ok()) << reader.error().to_string();
  EXPECT_FALSE(reader->recovery().complete());
  const std::vector<devices::SensorSample>& kept = reader->samples();
  ASSERT_GT(kept.size(), rec.samples.size() / 3);
  ASSERT_LT(kept.size(), rec.samples.size());
  for (size_t i = 0; i < kept.size(); ++i) ASSERT_TRUE(record::identical(kept[i], rec.samples[i])) << i;

  Session cut{reader->header(), kept};
  expect_replayed(cut, Schedule::WhenDue, "truncated");
}

TEST(Replay, AnotherScheduleThanRecordedIsSaidInTheNotes) {
  // Recorded at 100 Hz through the FIFO, replayed by the thesis's loop
  // without it: one accelerometer sample per 0.1 s cycle, the chip holds the
  // rest back, and the notes say what was not read back.
  const Session rec = record_session(sim::StickConfig{}, Schedule::WhenDue, from_seconds(2.0));
  ReacquireOptions o;
  o.schedule = Schedule::EveryCycle;
  auto r = reacquire(rec.header, rec.samples, o);
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  std::string all;
  for (const auto& n : r->notes) all += n + "\n";
  EXPECT_NE(all.find("accelerometer: recorded through its FIFO, replayed without it"), std::string::npos) << all;
  EXPECT_NE(all.find("recorded samples were not read back"), std::string::npos) << all;
  EXPECT_NE(all.find("waited past their time"), std::string::npos) << all;
  // What it did read is still the recording's, in order.
  const auto got = of(r->samples, SensorId::Accel), want = of(rec.samples, SensorId::Accel);
  ASSERT_GT(got.size(), 10u);
  for (size_t i = 0; i < got.size(); ++i) EXPECT_EQ(got[i].sample.raw, want[i].sample.raw) << i;
}

// ---- Errors ----

namespace {

std::string replay_error(const record::Header& h, const std::vector<devices::SensorSample>& samples) {
  auto r = reacquire(h, samples);
  EXPECT_FALSE(r.ok());
  return r ? "" : r.error().to_string();
}

const Session& short_session() {
  static const Session s = record_session(sim::StickConfig{}, Schedule::WhenDue, from_seconds(0.5));
  return s;
}

record::ChipInfo& chip(record::Header& h, SensorId s) {
  for (auto& c : h.chips)
    if (c.sensor == s) return c;
  throw std::runtime_error("no such chip");
}

void set_register(record::ChipInfo& c, uint8_t reg, uint8_t value) {
  for (auto& [r, v] : c.registers)
    if (r == reg) v = value;
}

}  // namespace

TEST(ReplayErrors, AHeaderWithoutChips) {
  record::Header h;
  EXPECT_NE(replay_error(h, {}).find("lists no chips"), std::string::npos);
}

TEST(ReplayErrors, AChipTheReplayCannotServeIsNamed) {
  record::Header h = short_session().header;
  chip(h, SensorId::Gyro).part = "MPU-6050";
  EXPECT_NE(replay_error(h, short_session().samples).find("MPU-6050@0x68"), std::string::npos);

  h = short_session().header;
  chip(h, SensorId::Accel).address = 0x42;  // the probe looks at 0x53 and 0x1D only
  const std::string e = replay_error(h, short_session().samples);
  EXPECT_NE(e.find("ADXL345@0x42"), std::string::npos) << e;

  h = short_session().header;
  chip(h, SensorId::Mag).chip_id = "H44";  // not an HMC5883L: the probe says so
  EXPECT_NE(replay_error(h, short_session().samples).find("HMC5883L@0x1E"), std::string::npos);

  h = short_session().header;
  chip(h, SensorId::Mag).chip_id = "48343";
  EXPECT_NE(replay_error(h, short_session().samples).find("chip_id \"48343\""), std::string::npos);

  h = short_session().header;
  set_register(chip(h, SensorId::Mag), 0x00, 0x1C);  // CRA rate code 111: reserved
  EXPECT_NE(replay_error(h, short_session().samples).find("CRA (0x00) = 0x1C"), std::string::npos);
}

TEST(ReplayErrors, TheIdentificationMayBeSpelledAsCharacters) {
  record::Header h = short_session().header;
  chip(h, SensorId::Mag).chip_id = "H43";  // as tests/record's headers spell it
  auto r = reacquire(h, short_session().samples);
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_EQ(r->samples.size(), short_session().samples.size());
}

TEST(ReplayErrors, ADriverWriteThatChangesTheRecordedConfigurationIsAnError) {
  // DATA_FORMAT with SELF_TEST set: no driver configuration writes it, so
  // the drivers would serve the counts under another DATA_FORMAT.
  record::Header h = short_session().header;
  set_register(chip(h, SensorId::Accel), 0x31, 0x80);
  const std::string e = replay_error(h, short_session().samples);
  EXPECT_NE(e.find("DATA_FORMAT (0x31) 0x80 -> 0x00"), std::string::npos) << e;
}

TEST(ReplayErrors, SamplesOutOfTimeOrder) {
  auto samples = short_session().samples;
  size_t first = 0, second = 0;
  for (size_t i = 0; i < samples.size(); ++i) {
    if (samples[i].sensor != SensorId::Gyro) continue;
    if (first == 0) first = i; else { second = i; break; }
  }
  std::swap(samples[first].sample.t, samples[second].sample.t);
  const std::string e = replay_error(short_session().header, samples);
  EXPECT_NE(e.find("recorded sample " + std::to_string(second) + " (gyroscope)"), std::string::npos) << e;
  EXPECT_NE(e.find("out of time order"), std::string::npos) << e;
}

TEST(ReplayErrors, ASampleOfASensorTheHeaderDoesNotList) {
  record::Header h = short_session().header;
  std::erase_if(h.chips, [](const record::ChipInfo& c) { return c.sensor == SensorId::Gyro; });
  EXPECT_NE(replay_error(h, short_session().samples).find("the header lists no gyroscope"), std::string::npos);
}

TEST(ReplayErrors, AGyroscopeSampleWithoutTemperature) {
  auto samples = short_session().samples;
  for (auto& s : samples)
    if (s.sensor == SensorId::Gyro) s.temperature_c.reset();
  EXPECT_NE(replay_error(short_session().header, samples).find("no die temperature"), std::string::npos);
}

TEST(ReplayErrors, AnUnknownScheduleInTheHeader) {
  record::Header h = short_session().header;
  h.extra = {{kScheduleKey, "hourly"}};
  const std::string e = replay_error(h, short_session().samples);
  EXPECT_NE(e.find("acquisition_schedule: schedule 'hourly'"), std::string::npos) << e;
}

TEST(ReplayErrors, APeriodInTheHeaderThatIsNotOne) {
  for (const char* bad : {"", "fast", "0", "-0.1", "0.1s", "nan", "1e9"}) {
    record::Header h = short_session().header;
    h.extra.emplace_back(kPeriodKey, bad);
    const std::string e = replay_error(h, short_session().samples);
    EXPECT_NE(e.find(std::string("acquisition_period_s: '") + bad + "' is not a period in seconds"), std::string::npos)
        << bad << ": " << e;
  }
}

TEST(ReplayLoop, TheHeaderNamesTheScheduleAndPeriodOlderRecordingsGetTheDefaults) {
  record::Header h;
  auto none = recorded_loop(h);
  ASSERT_TRUE(none.ok());
  EXPECT_EQ(none->schedule, runtime::Schedule::WhenDue);
  EXPECT_EQ(none->base_period, runtime::AcquisitionConfig{}.base_period);
  h.extra = {{kScheduleKey, schedule_name(runtime::Schedule::EveryCycle)}};
  auto thesis = recorded_loop(h);
  ASSERT_TRUE(thesis.ok());
  EXPECT_EQ(thesis->base_period, Nanos(100'000'000));  // the thesis's 0.1 s
  EXPECT_FALSE(thesis->accel_stream_fifo);
  h.extra.emplace_back(kPeriodKey, "0.05");
  auto set = recorded_loop(h);
  ASSERT_TRUE(set.ok());
  EXPECT_EQ(set->schedule, runtime::Schedule::EveryCycle);
  EXPECT_EQ(set->base_period, Nanos(50'000'000));
}

TEST(ReplayTemperature, EveryTempOutCountComesBackExactly) {
  // The driver's conversion (PS §3.1) inverted: all 65536 counts.
  for (int raw = devices::itg3200::kRawMin; raw <= devices::itg3200::kRawMax; ++raw) {
    const double t = devices::itg3200::temperature_c_from_raw(static_cast<int16_t>(raw));
    auto back = itg3200_temperature_counts(t);
    ASSERT_TRUE(back.ok()) << raw;
    ASSERT_EQ(*back, raw);
  }
  EXPECT_FALSE(itg3200_temperature_counts(200.0).ok());  // beyond 32767 counts
  EXPECT_FALSE(itg3200_temperature_counts(25.001).ok()); // between two counts: not a reading
  EXPECT_FALSE(itg3200_temperature_counts(std::numeric_limits<double>::quiet_NaN()).ok());
}
