// The live path of imulab serve on the emulated stick in real time, and the
// replay player: what the page receives is what src/processing computes,
// the fused orientation follows the emulator's truth, and the replay's
// controls do what they say.
#include <gtest/gtest.h>

#include <cmath>
#include <mutex>
#include <nlohmann/json.hpp>
#include <numbers>

#include "devices/probe/probe.hpp"
#include "devices/stick/sensor_stick.hpp"
#include "serve/motion.hpp"
#include "serve/replay_player.hpp"
#include "serve/stream.hpp"
#include "sim/stick.hpp"

namespace imulab::serve {
namespace {

using nlohmann::json;

double angle_deg(const Quat& a, const Quat& b) { return 2.0 * std::acos(std::min(1.0, std::abs(a.dot(b)))) * 180.0 / std::numbers::pi; }

// The tumble's angular rate is the derivative of its orientation: integrating
// the rate from q(0) for 20 s lands on q(20).
TEST(ServeMotion, TumbleRateIntegratesToItsOrientation) {
  const SlowTumble m;
  Quat q = m.at(Nanos(0)).orientation;
  const double dt = 1e-3;
  for (int i = 0; i < 20000; ++i) {
    const Vec3 w = m.at(from_seconds((i + 0.5) * dt)).angular_rate_rad_s;  // midpoint rule
    const double a = w.norm() * dt;
    if (a > 0) q = (q * Quat(Eigen::AngleAxisd(a, w.normalized()))).normalized();  // board-frame rate: right-multiply
  }
  EXPECT_LT(angle_deg(q, m.at(from_seconds(20.0)).orientation), 0.01);
  // It does move: 12 °/s of heading plus the rocking.
  EXPECT_GT(angle_deg(m.at(Nanos(0)).orientation, m.at(from_seconds(5.0)).orientation), 30.0);
}

struct Published {
  std::mutex mutex;
  std::vector<json> messages;
  void operator()(std::string m) {
    std::lock_guard lock(mutex);
    messages.push_back(json::parse(m));
  }
  std::vector<json> of(const char* type) {
    std::lock_guard lock(mutex);
    std::vector<json> out;
    for (const auto& m : messages)
      if (m["type"] == type) out.push_back(m);
    return out;
  }
};

TEST(ServeLive, FramesCarryTheProcessingAndTheFusionFollowsTheTruth) {
  MonotonicClock clock = MonotonicClock::since_now();
  sim::StickConfig sc;
  sc.errors.ideal = true;  // the truth is then what a perfect filter would give
  sim::EmulatedStick emulated(sc, clock);
  auto motion = std::make_shared<SlowTumble>();
  emulated.physics().set_motion(motion);
  const auto probe = devices::probe_sensor_stick(emulated.bus());
  std::vector<std::string> notes;
  devices::StickConfig drivers;
  drivers.accel.offsets = {0, 0, 0};  // not the thesis's -3, -3, -5 LSB: on ideal chips they would be a bias
  auto stick = devices::SensorStick::open(emulated.bus(), clock, probe, drivers, notes);
  ASSERT_TRUE(stick.ok()) << stick.error().to_string();
  auto& st = **stick;
  processing::Options po;
  po.gyro_period_s = to_seconds(st.gyro()->config().sample_period());
  po.fusion_filter = "ekf";
  po.declination_deg = emulated.physics().declination_deg();
  auto processor = processing::Processor::create(po);
  ASSERT_TRUE(processor.ok()) << processor.error().to_string();

  Published published;
  LiveOptions lo;
  lo.duration = from_seconds(3.0);
  auto r = run_live(clock, {st.accel(), st.gyro(), st.hmc5883l(), st.qmc5883l()}, std::move(*processor), "ekf", lo,
                    std::ref(published), [] { return ServerCounts{3, 0}; });
  ASSERT_TRUE(r.ok()) << r.error().to_string();

  const auto frames = published.of("frame");
  // 50 frames a second for 3 s (wall clock), give or take the start. The
  // run is paced by the wall clock: on a loaded machine (CI runs two tests at
  // once) periods are skipped and counted, so only the upper bound is tight;
  // what must hold exactly is below (every sample once, no frame lost).
  EXPECT_GE(frames.size(), 90u);
  EXPECT_LE(frames.size(), 155u);
  std::size_t accel = 0, gyro = 0, mag = 0;
  int64_t last_seq = 0;
  for (const auto& f : frames) {
    accel += f["accel"].size();
    gyro += f["gyro"].size();
    mag += f["mag"].size();
    EXPECT_EQ(f["seq"].get<int64_t>(), last_seq + 1);
    last_seq = f["seq"].get<int64_t>();
  }
  // Every sample acquired is in the stream, once (the chips' rates: 100, 125, 15 Hz).
  EXPECT_EQ(accel, r->counters[devices::SensorId::Accel].samples);
  EXPECT_EQ(gyro, r->counters[devices::SensorId::Gyro].samples);
  EXPECT_EQ(mag, r->counters[devices::SensorId::Mag].samples);
  // The chips' rates over the 3 s; the ADXL345's FIFO and the ITG-3200's
  // register keep the pace under load within a few samples, not exactly.
  EXPECT_NEAR(static_cast<double>(accel), 300.0, 45.0);
  EXPECT_NEAR(static_cast<double>(gyro), 375.0, 60.0);

  // The fused orientation after 1 s, against the emulator's truth at the
  // frame's time. The filters' north is magnetic (src/fusion/README.md), the
  // truth's is true north: the magnetic ENU frame is the true one turned
  // about up by the declination D (east positive), q_mag = Rz(D)·q_true.
  const Quat true_to_magnetic(Eigen::AngleAxisd(emulated.physics().declination_deg() * std::numbers::pi / 180.0, Vec3::UnitZ()));
  int compared = 0;
  double worst = 0.0;
  for (const auto& f : frames) {
    if (f["t_s"].is_null() || f["fused"].is_null() || f["t_s"].get<double>() < 1.0) continue;
    const auto q = f["fused"]["q"];
    const Quat fused(q[0].get<double>(), q[1].get<double>(), q[2].get<double>(), q[3].get<double>());
    worst = std::max(worst, angle_deg(fused, true_to_magnetic * motion->at(from_seconds(f["t_s"].get<double>())).orientation));
    ++compared;
  }
  EXPECT_GT(compared, 80);
  EXPECT_LT(worst, 3.0) << "the EKF on ideal sensors, 1 s after the start";
  // An accelerometer value is in SI: |a| = the site's g (the tumble has no linear acceleration; ideal chip: 4 mg LSB).
  // The last accelerometer sample streamed (the final frame, sent at stop, may carry none).
  const json* last_accel = nullptr;
  for (const auto& f : frames)
    if (!f["accel"].empty()) last_accel = &f["accel"].back();
  ASSERT_NE(last_accel, nullptr);
  const json& a = *last_accel;
  EXPECT_NEAR(std::hypot(a[1].get<double>(), a[2].get<double>(), a[3].get<double>()), emulated.physics().gravity_mps2(), 0.05);

  const auto health = published.of("health");
  ASSERT_GE(health.size(), 5u);
  const json& h = health.back();
  EXPECT_GT(h["loop"]["cycles"].get<uint64_t>(), 1000u);  // 3 s of 2.5 ms cycles
  EXPECT_EQ(h["loop"]["lateness_bins"].size(), LoopHealth::kBins + 1);
  uint64_t binned = 0;
  for (const auto& b : h["loop"]["lateness_bins"]) binned += b.get<uint64_t>();
  EXPECT_EQ(binned, h["loop"]["cycles"].get<uint64_t>());
  EXPECT_EQ(h["sensors"]["accelerometer"]["gaps"], 0);
  EXPECT_EQ(h["server"]["clients"], 3);
}

// A level board, 100 Hz accelerometer and 125 Hz gyro for 10 s (synthetic).
std::vector<devices::SensorSample> still_recording() {
  std::vector<devices::SensorSample> out;
  uint64_t seq_a = 0, seq_g = 0;
  for (int64_t t_us = 0; t_us <= 10'000'000; t_us += 1000) {
    if (t_us % 10'000 == 0) {
      devices::SensorSample s;
      s.sensor = devices::SensorId::Accel;
      s.sample.t = Nanos(t_us * 1000);
      s.sample.value = Vec3(0.0, 0.0, 9.80665);
      s.sequence = seq_a++;
      out.push_back(s);
    }
    if (t_us % 8'000 == 0) {
      devices::SensorSample s;
      s.sensor = devices::SensorId::Gyro;
      s.sample.t = Nanos(t_us * 1000);
      // Still for 2 s (the thesis's bias: the first 200 samples), then 0.1 rad/s about z.
      s.sample.value = Vec3(0.0, 0.0, t_us < 2'000'000 ? 0.0 : 0.1);
      s.temperature_c = 30.0;
      s.sequence = seq_g++;
      out.push_back(s);
    }
  }
  return out;
}

Result<processing::Processor> make() {
  processing::Options o;
  o.method = processing::Method::Thesis;  // gyro angles integrate after the first 200 samples (1.6 s)
  o.gyro_period_s = 0.008;
  return processing::Processor::create(o);
}

TEST(ServeReplay, ControlsPlayPauseSeekSpeed) {
  ReplayOptions ro;
  ro.start_playing = false;
  auto player = ReplayPlayer::create(still_recording(), make, "", ro);
  ASSERT_TRUE(player.ok()) << player.error().to_string();
  ReplayPlayer& p = **player;
  EXPECT_DOUBLE_EQ(p.duration_s(), 10.0);
  // Seek forwards then backwards: the estimate at 6 s is the one of a play from the start.
  const json at6 = json::parse(p.seek(6.0));
  EXPECT_EQ(at6["position_s"], 6.0);
  EXPECT_FALSE(at6["playing"].get<bool>());
  p.seek(9.0);
  p.seek(6.0);
  Published published;
  std::atomic<int> rounds{0};
  std::thread t([&] { p.run([&] { return ++rounds < 15; }, std::ref(published), {}); });
  t.join();
  auto frames = published.of("frame");
  ASSERT_EQ(frames.size(), 1u);  // paused: only the frame the seek asked for
  // The thesis integrates (rate − bias) × 0.008 s per sample after its first
  // 200 samples (bias 0 here); at 6 s the samples 250..750 turn: 501 × 0.1 × 0.008 rad.
  const double expected = 501 * 0.1 * 0.008 * 180.0 / std::numbers::pi;
  EXPECT_NEAR(frames[0]["angles"]["gyro_angle_deg"][2].get<double>(), expected, 1e-9);
  EXPECT_EQ(published.of("replay").back()["position_s"], 6.0);  // paused: it stays

  p.set_speed(4.0);
  p.play();
  rounds = 0;
  const auto t0 = std::chrono::steady_clock::now();
  std::thread t2([&] { p.run([&] { return std::chrono::steady_clock::now() - t0 < std::chrono::milliseconds(500); }, std::ref(published), {}); });
  t2.join();
  const ReplayState s = p.state();
  EXPECT_NEAR(s.position_s, 6.0 + 4.0 * 0.5, 0.25);  // 4× for 0.5 s of wall time
  EXPECT_TRUE(s.playing);
  p.pause();
  EXPECT_FALSE(p.state().playing);
  EXPECT_EQ(json::parse(p.set_speed(100.0))["speed"], kMaxSpeed);  // clamped (the parser refuses it before)
}

// With the default options a replay waits at 0, sending its state but no
// frame, until a client says play (a page opened after the server started
// would otherwise have missed the start, or the whole of a short recording).
TEST(ServeReplay, StartsPausedAtZeroUntilPlay) {
  auto player = ReplayPlayer::create(still_recording(), make, "");
  ASSERT_TRUE(player.ok()) << player.error().to_string();
  ReplayPlayer& p = **player;
  Published published;
  const auto t0 = std::chrono::steady_clock::now();
  p.run([&] { return std::chrono::steady_clock::now() - t0 < std::chrono::milliseconds(300); }, std::ref(published), {});
  EXPECT_TRUE(published.of("frame").empty());
  ASSERT_FALSE(published.of("replay").empty());
  EXPECT_FALSE(published.of("replay").front()["playing"].get<bool>());
  EXPECT_EQ(published.of("replay").back()["position_s"], 0.0);
  EXPECT_FALSE(p.state().playing);
  EXPECT_EQ(p.state().position_s, 0.0);

  EXPECT_TRUE(json::parse(p.play())["playing"].get<bool>());
  const auto t1 = std::chrono::steady_clock::now();
  p.run([&] { return std::chrono::steady_clock::now() - t1 < std::chrono::milliseconds(300); }, std::ref(published), {});
  EXPECT_FALSE(published.of("frame").empty());
  EXPECT_NEAR(p.state().position_s, 0.3, 0.1);  // 1x for 0.3 s of wall time
}

TEST(ServeReplay, RefusesAnEmptyRecording) {
  auto p = ReplayPlayer::create({}, make, "");
  ASSERT_FALSE(p.ok());
  EXPECT_EQ(p.error().message, "the recording holds no sample to replay");
}

// A recording's order is kept (imulab replay's), and a back-dated sample
// plays with the later one before it: FIFO entries come after the samples
// read before them.
TEST(ServeReplay, KeepsTheRecordingsOrder) {
  auto r = still_recording();
  std::swap(r[1], r[2]);  // gyro samples at 0.008 s then 0 s
  ASSERT_GT(r[1].sample.t, r[2].sample.t);
  ReplayOptions ro;
  ro.start_playing = false;
  auto p = ReplayPlayer::create(r, make, "", ro);
  ASSERT_TRUE(p.ok());
  EXPECT_DOUBLE_EQ((*p)->duration_s(), 10.0);
  (*p)->seek(0.008);
  Published published;
  int rounds = 0;
  (*p)->run([&] { return ++rounds < 3; }, std::ref(published), {});
  const auto frames = published.of("frame");
  ASSERT_EQ(frames.size(), 1u);
  // Both played at 0.008 s, in the recorded order: the last one fed is r[2], stamped 0 s.
  EXPECT_EQ(frames[0]["t_s"], 0.0);
}

}  // namespace
}  // namespace imulab::serve
