// Recordings made the way `imulab record` makes them (apps/imulab/cmd_record.cpp):
// the emulated stick probed and opened with devices::SensorStick, a header
// with the probe's ID registers and each chip's register snapshot read from
// the bus, then runtime::Acquisition under runtime::PeriodicExecutor in
// virtual time. The samples are the known truth a replay must give back.
#pragma once

#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "devices/probe/probe.hpp"
#include "devices/stick/sensor_stick.hpp"
#include "record/recording.hpp"
#include "replay/chip_description.hpp"
#include "replay/replay.hpp"
#include "runtime/periodic_executor.hpp"
#include "sim/stick.hpp"

namespace imulab::replay::testing {

using devices::SensorId;

struct Session {
  record::Header header;
  std::vector<devices::SensorSample> samples;
};

// The header `imulab record` writes, less the host, time and calibration.
inline record::Header header_of(bus::I2cBus& bus, const devices::ProbeReport& probe, devices::SensorStick& stick,
                                runtime::Schedule schedule) {
  record::Header h;
  h.emulated = true;
  h.extra = {{kScheduleKey, schedule_name(schedule)}};
  h.chips = describe_chips(bus, probe, stick);
  return h;
}

inline runtime::AcquisitionConfig config_for(runtime::Schedule s) {
  return s == runtime::Schedule::EveryCycle ? runtime::AcquisitionConfig::thesis() : runtime::AcquisitionConfig{};
}

// `duration` of virtual time on the emulated stick `sim`, drivers configured by `drivers`.
inline Session record_session(const sim::StickConfig& sim, runtime::Schedule schedule, Nanos duration,
                              const devices::StickConfig& drivers = {}) {
  Session out;
  VirtualClock clock;
  sim::EmulatedStick stick(sim, clock);
  const devices::ProbeReport probe = devices::probe_sensor_stick(stick.bus());
  std::vector<std::string> notes;
  auto opened = devices::SensorStick::open(stick.bus(), clock, probe, drivers, notes);
  EXPECT_TRUE(opened.ok()) << opened.error().to_string();
  if (!opened) return out;
  devices::SensorStick& st = **opened;
  out.header = header_of(stick.bus(), probe, st, schedule);

  const runtime::AcquisitionConfig ac = config_for(schedule);
  runtime::SampleRing ring(1024);
  runtime::Acquisition acq({st.accel(), st.gyro(), st.hmc5883l(), st.qmc5883l()}, clock, ring, ac);
  const auto collect = [&] {
    devices::SensorSample r;
    while (ring.try_pop(r)) out.samples.push_back(r);
  };
  runtime::FunctionTask task([&] { return acq.initialise(); },
                             [&](const runtime::CycleInfo&) {
                               acq.cycle();
                               collect();
                               return runtime::CycleAction::Continue;
                             },
                             [&] {
                               acq.finalise();
                               collect();
                             });
  runtime::ExecutorConfig ec;
  ec.period = ac.base_period;
  ec.duration = duration;
  runtime::PeriodicExecutor ex(clock, ec);
  auto r = ex.run(task);
  EXPECT_TRUE(r.ok()) << r.error().to_string();
  for (const auto& c : acq.counters().sensor) EXPECT_EQ(c.dropped, 0u);
  return out;
}

inline std::vector<devices::SensorSample> of(const std::vector<devices::SensorSample>& v, SensorId s) {
  std::vector<devices::SensorSample> out;
  for (const auto& r : v)
    if (r.sensor == s) out.push_back(r);
  return out;
}

inline bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// One re-acquired sample against its recorded one: raw counts, SI values
// (bit for bit, NaN included), flags and temperature.
inline ::testing::AssertionResult same_sample(const devices::SensorSample& got, const devices::SensorSample& want) {
  const auto& a = got.sample;
  const auto& b = want.sample;
  if (a.raw != b.raw) return ::testing::AssertionFailure() << "raw counts differ";
  for (int k = 0; k < 3; ++k)
    if (!same_bits(a.value[k], b.value[k]))
      return ::testing::AssertionFailure() << "value axis " << k << ": " << a.value[k] << " vs " << b.value[k];
  if (a.flags != b.flags) return ::testing::AssertionFailure() << "flags " << a.flags << " vs " << b.flags;
  if (got.temperature_c.has_value() != want.temperature_c.has_value() ||
      (want.temperature_c && !same_bits(*got.temperature_c, *want.temperature_c)))
    return ::testing::AssertionFailure() << "temperature differs";
  return ::testing::AssertionSuccess();
}

// Per sensor: the same samples in the same order, none missing or extra,
// each time within `bound(sensor)` of the recorded one. Returns the worst
// time difference per sensor.
template <class Bound>
std::map<SensorId, Nanos> expect_same_samples(const std::vector<devices::SensorSample>& got,
                                              const std::vector<devices::SensorSample>& want, Bound&& bound,
                                              const std::string& context) {
  std::map<SensorId, Nanos> worst;
  for (SensorId s : devices::kAllSensors) {
    const auto g = of(got, s), w = of(want, s);
    EXPECT_EQ(g.size(), w.size()) << context << ": " << devices::sensor_name(s);
    Nanos& wt = worst[s];
    for (size_t i = 0; i < std::min(g.size(), w.size()); ++i) {
      const std::string at = context + ": " + devices::sensor_name(s) + " sample " + std::to_string(i);
      const auto same = same_sample(g[i], w[i]);
      EXPECT_TRUE(same) << at;
      const Nanos d(std::abs((g[i].sample.t - w[i].sample.t).count()));
      wt = std::max(wt, d);
      EXPECT_LE(d, bound(s)) << at << ": " << to_seconds(g[i].sample.t - w[i].sample.t) * 1e3
                             << " ms from the recorded time";
      if (!same || d > bound(s)) break;  // one failure per sensor says it
    }
  }
  return worst;
}

}  // namespace imulab::replay::testing
