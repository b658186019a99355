// Multi-rate acquisition on the emulated Sensor Stick in virtual time: each
// sensor at its configured output rate (the chips' datasheet rates are the
// truth: ADXL345 BW_RATE 0x0A = 100 Hz, ITG-3200 1 kHz / (7 + 1) = 125 Hz,
// HMC5883L CRA rate 3 Hz or 15 Hz), timestamps per sensor strictly
// increasing and spaced by the output period, nothing lost from the FIFO,
// and the thesis's single 0.1 s loop as the other schedule.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <vector>

#include "bus/fault_bus.hpp"
#include "runtime/acquisition.hpp"
#include "runtime/periodic_executor.hpp"
#include "runtime/ring_writer.hpp"
#include "runtime/stop_signal.hpp"
#include "sim/physics.hpp"
#include "sim/stick.hpp"

using namespace imulab;
using namespace imulab::runtime;
using namespace imulab::devices;

namespace {

constexpr Nanos ms(int64_t v) { return Nanos(v * 1'000'000); }

struct Rig {
  VirtualClock clock;
  sim::StickConfig sim_config;
  std::unique_ptr<sim::EmulatedStick> stick;
  std::unique_ptr<adxl345::Adxl345> accel;
  std::unique_ptr<itg3200::Itg3200> gyro;
  std::unique_ptr<hmc5883l::Hmc5883l> mag;

  explicit Rig(hmc5883l::OutputRate mag_rate = hmc5883l::OutputRate::k3Hz,
               adxl345::FifoMode fifo = adxl345::FifoMode::Bypass) {
    stick = std::make_unique<sim::EmulatedStick>(sim_config, clock);
    adxl345::Config ac;
    ac.fifo_mode = fifo;
    accel = std::make_unique<adxl345::Adxl345>(stick->bus(), 0x53, clock, ac);
    gyro = std::make_unique<itg3200::Itg3200>(stick->bus(), 0x68, clock);
    hmc5883l::Config mc;
    mc.rate = mag_rate;
    mag = std::make_unique<hmc5883l::Hmc5883l>(stick->bus(), 0x1E, clock, mc);
    EXPECT_TRUE(accel->initialise().ok());
    EXPECT_TRUE(gyro->initialise().ok());
    EXPECT_TRUE(mag->initialise().ok());
  }
  AcquisitionDevices devices() { return {accel.get(), gyro.get(), mag.get(), nullptr}; }
};

struct RunResult {
  std::map<SensorId, std::vector<devices::SensorSample>> records;
  LoopSummary loop;
  AcquisitionCounters counters;
  Nanos start{0};
};

// Runs the acquisition under the executor for `duration` of virtual time;
// the ring is consumed by a RingWriter thread, as the recorder will.
RunResult acquire(Rig& rig, AcquisitionConfig cfg, Nanos duration) {
  RunResult out;
  SampleRing ring(8192);
  Acquisition acq(rig.devices(), rig.clock, ring, cfg);
  RingWriter<devices::SensorSample> writer(ring, [&](const devices::SensorSample& r) { out.records[r.sensor].push_back(r); });
  writer.start();
  ExecutorConfig ec;
  ec.period = cfg.base_period;
  ec.duration = duration;
  ec.cost_histogram = {Nanos(10'000), 1000};  // 10 µs bins up to 10 ms: I2C bursts are milliseconds
  PeriodicExecutor ex(rig.clock, ec);
  FunctionTask task([&] { return acq.initialise(); },
                    [&](const CycleInfo&) {
                      acq.cycle();
                      return CycleAction::Continue;
                    },
                    [&] { acq.finalise(); });
  out.start = rig.clock.now();
  auto r = ex.run(task);
  writer.stop();
  EXPECT_TRUE(r.ok()) << r.error().to_string();
  if (r.ok()) out.loop = *r;
  out.counters = acq.counters();
  return out;
}

size_t count_in(const std::vector<devices::SensorSample>& v, Nanos from, Nanos to) {
  return static_cast<size_t>(std::count_if(v.begin(), v.end(), [&](const devices::SensorSample& r) {
    return r.sample.t >= from && r.sample.t < to;
  }));
}

// Per sensor: sequence 0, 1, 2, ...; strictly increasing times spaced by
// the period within `tolerance`; the driver's sample counter moving by one.
void expect_regular(const std::vector<devices::SensorSample>& v, Nanos period, Nanos tolerance, const char* what) {
  ASSERT_GE(v.size(), 2u) << what;
  Nanos worst{0};
  for (size_t i = 1; i < v.size(); ++i) {
    EXPECT_EQ(v[i].sequence, i) << what;
    const Nanos dt = v[i].sample.t - v[i - 1].sample.t;
    ASSERT_GT(dt, Nanos(0)) << what << " sample " << i;
    worst = std::max(worst, Nanos(std::abs((dt - period).count())));
    EXPECT_EQ(v[i].sample.counters.samples, v[i - 1].sample.counters.samples + 1) << what << " sample " << i;
  }
  EXPECT_LE(worst, tolerance) << what << ": worst |dt - period| " << to_seconds(worst) * 1e3 << " ms";
  std::printf("%s: %zu samples, worst |dt - period| %.3f ms (tolerance %.3f ms)\n", what, v.size(),
              to_seconds(worst) * 1e3, to_seconds(tolerance) * 1e3);
}

class AcquisitionTest : public ::testing::Test {
 protected:
  void SetUp() override { clear_stop_request(); }
};

}  // namespace

TEST_F(AcquisitionTest, MultiRateEachSensorAtItsOutputRateForTenSeconds) {
  for (auto mag_rate : {hmc5883l::OutputRate::k3Hz, hmc5883l::OutputRate::k15Hz}) {
    Rig rig(mag_rate);
    AcquisitionConfig cfg;  // WhenDue, 2.5 ms base, accelerometer FIFO in stream mode
    const RunResult r = acquire(rig, cfg, from_seconds(11.0));
    const double mag_hz = hmc5883l::output_rate_hz(mag_rate);
    // A 10 s window away from the start-up.
    const Nanos from = r.start + from_seconds(0.5), to = from + from_seconds(10.0);
    const auto& a = r.records.at(SensorId::Accel);
    const auto& g = r.records.at(SensorId::Gyro);
    const auto& m = r.records.at(SensorId::Mag);
    EXPECT_NEAR(double(count_in(a, from, to)), 100.0 * 10, 1.0);
    EXPECT_NEAR(double(count_in(g, from, to)), 125.0 * 10, 1.0);
    EXPECT_NEAR(double(count_in(m, from, to)), mag_hz * 10, 1.0);

    // A sample is stamped when it is read: at most one base period after
    // the chip made it, plus the time the cycle takes on the bus before
    // the read, plus one more base period when the budget deferred it.
    const Nanos tolerance = cfg.base_period * 2 + r.loop.cost.max;
    expect_regular(a, ms(10), tolerance, "accelerometer");
    expect_regular(g, ms(8), tolerance, "gyroscope");
    expect_regular(m, from_seconds(1.0 / mag_hz), tolerance, "magnetometer");
    // Over the whole run the mean spacing is the output period itself.
    EXPECT_NEAR(to_seconds(g.back().sample.t - g.front().sample.t) / double(g.size() - 1), 0.008, 2e-6);
    EXPECT_NEAR(to_seconds(a.back().sample.t - a.front().sample.t) / double(a.size() - 1), 0.010, 2e-6);

    // Nothing lost: no FIFO overrun, no ring drop, no bus error.
    // (The first drain may report an overrun from before the acquisition
    // began: between the driver's initialise in bypass mode and the switch to
    // stream mode, unread data were replaced. None may follow.)
    EXPECT_EQ(a.back().sample.counters.overflows, a.front().sample.counters.overflows);
    for (const SensorCounters& c : r.counters.sensor) {
      EXPECT_EQ(c.dropped, 0u);
      EXPECT_EQ(c.errors, 0u);
    }
    for (const auto& s : a) EXPECT_NE(s.sample.flags & kFromFifo, 0u);
    EXPECT_EQ(r.counters[SensorId::Accel].samples, a.size());
    EXPECT_EQ(r.counters[SensorId::Gyro].samples, g.size());
    // The loop: every period of 2.5 ms in 11 s either ran or was counted as skipped.
    EXPECT_EQ(r.loop.cycles + r.loop.skipped_periods, 4400u);
    // The budget keeps I2C bursts inside the cycles; only the first cycle,
    // which polls every chip before any read cost is known, may overrun.
    EXPECT_LE(r.loop.overruns, 1u);
    std::printf("mag %.0f Hz: cycles %llu, overruns %llu, skipped %llu, cost max %.3f ms mean %.3f ms, deferred %llu, "
                "polls a/g/m %llu/%llu/%llu\n",
                mag_hz, (unsigned long long)r.loop.cycles, (unsigned long long)r.loop.overruns,
                (unsigned long long)r.loop.skipped_periods, to_seconds(r.loop.cost.max) * 1e3,
                to_seconds(r.loop.cost.mean) * 1e3, (unsigned long long)r.counters.deferred,
                (unsigned long long)r.counters[SensorId::Accel].polls,
                (unsigned long long)r.counters[SensorId::Gyro].polls,
                (unsigned long long)r.counters[SensorId::Mag].polls);
  }
}

TEST_F(AcquisitionTest, ThesisLoopReadsEverySensorOncePerTenthOfASecond) {
  Rig rig;  // bypass FIFO, 3 Hz magnetometer: the thesis's registers (SPEC §1)
  const RunResult r = acquire(rig, AcquisitionConfig::thesis(), from_seconds(10.0));
  EXPECT_EQ(r.loop.cycles, 100u);
  EXPECT_EQ(r.loop.overruns, 0u);
  // Accelerometer and gyroscope have a new sample at every 0.1 s cycle.
  EXPECT_EQ(r.records.at(SensorId::Accel).size(), 100u);
  EXPECT_EQ(r.records.at(SensorId::Gyro).size(), 100u);
  // The 3 Hz magnetometer has one every third or fourth cycle.
  EXPECT_NEAR(double(r.records.at(SensorId::Mag).size()), 30.0, 1.0);
  expect_regular(r.records.at(SensorId::Accel), ms(100), ms(10) + r.loop.cost.max, "accelerometer");
  expect_regular(r.records.at(SensorId::Gyro), ms(100), ms(8) + r.loop.cost.max, "gyroscope");
  // One configuration register of each chip re-read per cycle.
  EXPECT_EQ(r.counters[SensorId::Gyro].config_checks, 100u);
  EXPECT_EQ(rig.accel->config().fifo_mode, adxl345::FifoMode::Bypass);  // the thesis's mode is kept
}

TEST_F(AcquisitionTest, ThesisLoopWithTheFifoInStreamModeGetsEveryAccelerometerSample) {
  Rig rig(hmc5883l::OutputRate::k3Hz, adxl345::FifoMode::Stream);
  const RunResult r = acquire(rig, AcquisitionConfig::thesis(), from_seconds(10.0));
  const auto& a = r.records.at(SensorId::Accel);
  // Ten FIFO entries per 0.1 s cycle, back-dated 10 ms apart: every one the chip made in the 10 s.
  EXPECT_NEAR(double(count_in(a, r.start, r.start + from_seconds(10))), 1000.0, 1.0);
  expect_regular(a, ms(10), ms(2) + r.loop.cost.max, "accelerometer");
  EXPECT_EQ(a.back().sample.counters.overflows, 0u);
}

TEST_F(AcquisitionTest, ConfigurationErrorsNameWhatIsWrong) {
  Rig rig;
  SampleRing ring(16);
  AcquisitionConfig cfg;
  cfg.base_period = ms(5);  // more than half the gyro's 8 ms: it would be overwritten unread
  Acquisition acq(rig.devices(), rig.clock, ring, cfg);
  auto st = acq.initialise();
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().kind, ErrorKind::InvalidArgument);
  EXPECT_NE(st.error().message.find("gyroscope"), std::string::npos) << st.error().message;
  Acquisition none({}, rig.clock, ring, {});
  EXPECT_FALSE(none.initialise().ok());
}

TEST_F(AcquisitionTest, AMultiRatePeriodMustDrainTheAccelerometerFifoWithinHalfItsSpan) {
  // The ADXL345 alone, streaming at 100 Hz: its 32-sample FIFO spans 320 ms
  // (datasheet p. 21), so a loop may wake as seldom as every 160 ms.
  Rig rig(hmc5883l::OutputRate::k3Hz, adxl345::FifoMode::Stream);
  AcquisitionDevices accel_only = rig.devices();
  accel_only.gyro = nullptr;
  accel_only.hmc5883l = nullptr;
  SampleRing ring(64);
  AcquisitionConfig cfg;
  cfg.base_period = ms(160);
  EXPECT_TRUE(Acquisition(accel_only, rig.clock, ring, cfg).initialise().ok());
  cfg.base_period = ms(161);
  auto st = Acquisition(accel_only, rig.clock, ring, cfg).initialise();
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().kind, ErrorKind::InvalidArgument);
  EXPECT_NE(st.error().message.find("32 samples the accelerometer's FIFO holds (320"), std::string::npos)
      << st.error().message;
}

TEST_F(AcquisitionTest, FailedReadsAreRetriedNextCycleAndSaturatedSamplesCounted) {
  // The ITG-3200 on a turntable at 2500 °/s about z, beyond its ±2000 °/s
  // range (PS p. 7): the z output clips at 32767 counts (2279 °/s) and every
  // sample is saturated. Three transfers to it fail (NACK) mid-run.
  VirtualClock clock;
  sim::StickConfig config;
  config.accel_present = false;
  config.mag_present = false;
  sim::EmulatedStick stick(config, clock);
  stick.physics().set_motion(
      std::make_shared<sim::ConstantRotation>(Quat::Identity(), Vec3::UnitZ(), 2500.0 * M_PI / 180.0));
  bus::FaultBus faulty(stick.bus());
  itg3200::Itg3200 gyro(faulty, 0x68, clock);
  ASSERT_TRUE(gyro.initialise().ok());
  // The ready-bit polls (INT_STATUS, PS p. 27) fail; the configuration re-checks still pass.
  faulty.add({.kind = bus::FaultRule::Kind::NackRegister, .address = 0x68, .reg = 0x1A, .skip = 40, .count = 3});
  SampleRing ring(1024);
  AcquisitionDevices devices;
  devices.gyro = &gyro;
  Acquisition acq(devices, clock, ring);
  ASSERT_TRUE(acq.initialise().ok());
  const Nanos start = clock.now();
  for (int i = 1; i <= 400; ++i) {  // 1 s of 2.5 ms cycles, on absolute deadlines (reads take bus time)
    clock.sleep_until(start + i * ms(5) / 2);
    acq.cycle();
  }
  const SensorCounters& k = acq.counters()[SensorId::Gyro];
  EXPECT_EQ(faulty.injected(), 3u);
  EXPECT_EQ(k.errors, 3u);
  EXPECT_EQ(k.retries, 3u);  // each failed poll was followed by one more, a cycle later
  EXPECT_EQ(k.saturated, k.samples);
  std::vector<Nanos> times;
  for (devices::SensorSample s; ring.try_pop(s);) {
    EXPECT_NE(s.sample.flags & kSaturatedZ, 0u);
    EXPECT_EQ(s.sample.raw[2], 32767);
    times.push_back(s.sample.t);
  }
  ASSERT_EQ(times.size(), k.samples);
  // Every sample the chip made from its first (50 ms after power-on) to the
  // end, less at most the three the failed polls let be overwritten.
  const double made = to_seconds(times.back() - times.front()) / to_seconds(gyro.config().sample_period()) + 1.0;
  EXPECT_LE(double(k.samples), std::round(made));
  EXPECT_GE(double(k.samples), std::round(made) - 3.0);
  EXPECT_GT(k.samples, 100u);
}

TEST_F(AcquisitionTest, AFullRingDropsAndCountsSamplesTheProducerNeverWaits) {
  Rig rig;
  SampleRing ring(16);  // nobody consumes
  Acquisition acq(rig.devices(), rig.clock, ring, {});
  ASSERT_TRUE(acq.initialise().ok());
  for (int i = 0; i < 400; ++i) {  // 1 s of 2.5 ms cycles
    rig.clock.sleep_until(rig.clock.now() + Nanos(2'500'000));
    acq.cycle();
  }
  uint64_t samples = 0, dropped = 0;
  for (const auto& c : acq.counters().sensor) {
    samples += c.samples;
    dropped += c.dropped;
  }
  EXPECT_EQ(samples, 16u);
  EXPECT_EQ(dropped, ring.dropped());
  EXPECT_GT(dropped, 200u);  // ~100 + 125 + 3 samples made in that second
  // Sequence numbers keep counting through drops: the consumer sees the gap.
  devices::SensorSample rec;
  uint64_t last_gyro = 0;
  while (ring.try_pop(rec)) {
    if (rec.sensor == SensorId::Gyro) last_gyro = rec.sequence;
  }
  for (int i = 0; i < 40; ++i) {
    rig.clock.sleep_until(rig.clock.now() + Nanos(2'500'000));
    acq.cycle();
  }
  bool found = false;
  while (ring.try_pop(rec)) {
    if (rec.sensor == SensorId::Gyro && !found) {
      found = true;
      EXPECT_GT(rec.sequence, last_gyro + 100);  // ~125 gyro samples were dropped in between
    }
  }
  EXPECT_TRUE(found);
}

TEST_F(AcquisitionTest, AMagnetometerResetIntoSingleMeasurementModeIsFoundAndReconfigured) {
  // An HMC5883L power-cycled behind the driver's back comes up in
  // single-measurement mode (MR 0x01, DS p.14 Table 10): one measurement,
  // then RDY never again. Its re-check rides on its reads, so only the
  // stall re-check finds it (tests/soak found it dead for good before).
  Rig rig(hmc5883l::OutputRate::k15Hz);
  SampleRing ring(4096);
  Acquisition acq(rig.devices(), rig.clock, ring, {});
  ASSERT_TRUE(acq.initialise().ok());
  auto run_for = [&](double seconds) {
    for (int i = 0; i < int(seconds * 400); ++i) {
      rig.clock.sleep_until(rig.clock.now() + Nanos(2'500'000));
      acq.cycle();
    }
  };
  run_for(2.0);
  // Three resets, each a different number of magnetometer reads after the
  // last, so the round-robin re-check stands at each of CRA, CRB and MR
  // once: whichever register it reads next must lead to the reset.
  for (uint64_t k = 1; k <= 3; ++k) {
    run_for(double(k) / 15.0);
    const uint64_t before = acq.counters()[SensorId::Mag].samples;
    ASSERT_TRUE(rig.stick->bus().reset_device(0x1E));
    run_for(3.0);
    EXPECT_EQ(rig.mag->counters().reconfigurations, k);
    // 15 Hz for 3 s, less what the reset and the stall cost (< 1 s).
    EXPECT_GT(acq.counters()[SensorId::Mag].samples - before, 30u) << "reset " << k;
  }
  EXPECT_EQ(acq.counters()[SensorId::Mag].errors, 0u);
  std::printf("magnetometer: stalls %llu, config mismatches %llu\n", (unsigned long long)acq.counters()[SensorId::Mag].stalls,
              (unsigned long long)rig.mag->counters().config_mismatches);
}
