#include "serve/replay_player.hpp"

#include <algorithm>
#include <chrono>
#include <thread>

namespace imulab::serve {

Result<std::unique_ptr<ReplayPlayer>> ReplayPlayer::create(std::vector<devices::SensorSample> samples,
                                                           MakeProcessor make, std::string filter,
                                                           ReplayOptions options) {
  if (samples.empty()) return make_error(ErrorKind::InvalidArgument, "the recording holds no sample to replay");
  IMULAB_TRY_ASSIGN(auto processor, make());
  FrameBuilder builder(std::move(processor), filter);
  return std::unique_ptr<ReplayPlayer>(
      new ReplayPlayer(std::move(samples), std::move(make), std::move(builder), std::move(filter), options));
}

ReplayPlayer::ReplayPlayer(std::vector<devices::SensorSample> samples, MakeProcessor make, FrameBuilder builder,
                           std::string filter, ReplayOptions options)
    : samples_(std::move(samples)),
      make_(std::move(make)),
      filter_(std::move(filter)),
      options_(options),
      builder_(std::move(builder)),
      playing_(options.start_playing) {
  play_t_.reserve(samples_.size());
  Nanos latest = samples_.front().sample.t;
  t0_ = latest;
  for (const auto& s : samples_) {
    latest = std::max(latest, s.sample.t);
    t0_ = std::min(t0_, s.sample.t);
    play_t_.push_back(latest);
  }
  duration_s_ = to_seconds(latest - t0_);
}

void ReplayPlayer::advance_to(double position_s, bool send) {
  position_s = std::clamp(position_s, 0.0, duration_s_);
  if (position_s < position_s_) {
    // Back to the start: the processor made again (create() proved it can be).
    auto p = make_();
    if (p) builder_.restart(std::move(*p));
    next_ = 0;
  }
  const Nanos until = t0_ + from_seconds(position_s);
  while (next_ < samples_.size() && play_t_[next_] <= until) builder_.feed(samples_[next_++]);
  if (!send) builder_.clear_batch();
  position_s_ = position_s;
}

ReplayState ReplayPlayer::state_locked() const {
  ReplayState s;
  s.playing = playing_;
  s.speed = speed_;
  s.position_s = position_s_;
  s.duration_s = duration_s_;
  s.at_end = next_ >= samples_.size();
  return s;
}

ReplayState ReplayPlayer::state() const {
  std::lock_guard lock(mutex_);
  return state_locked();
}

uint64_t ReplayPlayer::frames() const {
  std::lock_guard lock(mutex_);
  return frames_;
}

std::string ReplayPlayer::play() {
  std::lock_guard lock(mutex_);
  if (next_ >= samples_.size()) advance_to(0.0, false);  // play at the end starts again
  playing_ = true;
  state_changed_ = true;
  return replay_json(state_locked());
}

std::string ReplayPlayer::pause() {
  std::lock_guard lock(mutex_);
  playing_ = false;
  state_changed_ = true;
  return replay_json(state_locked());
}

std::string ReplayPlayer::seek(double position_s) {
  std::lock_guard lock(mutex_);
  advance_to(position_s, false);
  state_changed_ = true;
  seeked_ = true;
  return replay_json(state_locked());
}

std::string ReplayPlayer::set_speed(double speed) {
  std::lock_guard lock(mutex_);
  speed_ = std::clamp(speed, kMinSpeed, kMaxSpeed);
  state_changed_ = true;
  return replay_json(state_locked());
}

void ReplayPlayer::run(const std::function<bool()>& keep_going, const std::function<void(std::string)>& publish,
                       const std::function<ServerCounts()>& server_counts) {
  using clock = std::chrono::steady_clock;
  auto last = clock::now();
  auto next_state = last;
  auto next_health = last;
  const auto frame = std::chrono::nanoseconds(options_.frame_period.count());
  auto next_frame = last + frame;
  while (keep_going()) {
    std::this_thread::sleep_until(next_frame);
    const auto now = clock::now();
    next_frame = std::max(next_frame + frame, now);
    std::vector<std::string> out;
    {
      std::lock_guard lock(mutex_);
      const double dt_s = std::chrono::duration<double>(now - last).count();
      last = now;
      const bool was_playing = playing_;
      if (playing_) {
        advance_to(position_s_ + dt_s * speed_, true);
        if (next_ >= samples_.size()) {
          playing_ = false;  // the end: stay there, paused
          state_changed_ = true;
        }
      }
      if ((was_playing || seeked_) && !builder_.empty()) {
        out.push_back(builder_.take_frame());
        ++frames_;
      }
      seeked_ = false;
      if (state_changed_ || now >= next_state) {
        out.push_back(replay_json(state_locked()));
        state_changed_ = false;
        next_state = now + std::chrono::nanoseconds(options_.state_period.count());
      }
      if (now >= next_health) {
        out.push_back(health_json(builder_.health(), std::nullopt, server_counts ? server_counts() : ServerCounts{}));
        next_health = now + std::chrono::nanoseconds(options_.health_period.count());
      }
    }
    for (auto& m : out) publish(std::move(m));
  }
}

}  // namespace imulab::serve
