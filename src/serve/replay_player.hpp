// `imulab serve --replay FILE`: a recording's samples played on the wall
// clock through the same FrameBuilder (and so the same Processor) as live
// data, with play / pause / seek / speed from any client. Playback is
// shared: every client sees the same position (one acquisition, one
// replay).
#pragma once

#include <functional>
#include <mutex>
#include <string>
#include <vector>

#include "core/result.hpp"
#include "devices/sample.hpp"
#include "serve/protocol.hpp"
#include "serve/stream.hpp"

namespace imulab::serve {

struct ReplayOptions {
  Nanos frame_period{20'000'000};
  Nanos state_period{250'000'000};  // a replay message at least this often (the page's position slider)
  Nanos health_period{500'000'000};
  // A replay starts paused at 0 and plays when a client says play: started
  // playing with the server, a short recording was over before a page could
  // open (the browser takes seconds to start), and the person saw only its end.
  bool start_playing = false;
};

class ReplayPlayer {
 public:
  using MakeProcessor = std::function<Result<processing::Processor>()>;
  // `samples` in a recording's order: the order `imulab replay` feeds them
  // in, kept. A recording is not strictly in time order (FIFO entries are
  // back-dated by up to 32 output periods, after samples of other sensors
  // read before them), so a sample plays when the position reaches the
  // latest time of it and every sample before it. The processor is made again
  // for every seek backwards: the estimate at a position is the one a play
  // from the start gives there.
  static Result<std::unique_ptr<ReplayPlayer>> create(std::vector<devices::SensorSample> samples,
                                                      MakeProcessor make_processor, std::string filter,
                                                      ReplayOptions options = {});

  // Plays until `keep_going` says no (checked every frame); calls `publish`
  // with frames, replay states and health messages. Wall-clock paced
  // (steady_clock).
  void run(const std::function<bool()>& keep_going, const std::function<void(std::string)>& publish,
           const std::function<ServerCounts()>& server_counts);

  // Controls, from any thread; each returns the replay state message.
  std::string play();
  std::string pause();
  std::string seek(double position_s);
  std::string set_speed(double speed);
  ReplayState state() const;
  double duration_s() const { return duration_s_; }
  uint64_t frames() const;

 private:
  ReplayPlayer(std::vector<devices::SensorSample> samples, MakeProcessor make, FrameBuilder builder,
               std::string filter, ReplayOptions options);
  // Under mutex_: feeds samples up to position_ (seek backwards: from the start).
  void advance_to(double position_s, bool send);
  ReplayState state_locked() const;

  std::vector<devices::SensorSample> samples_;
  std::vector<Nanos> play_t_;  // running maximum of the samples' times: when each plays
  MakeProcessor make_;
  std::string filter_;
  ReplayOptions options_;
  Nanos t0_{0};
  double duration_s_ = 0.0;
  mutable std::mutex mutex_;
  FrameBuilder builder_;
  std::size_t next_ = 0;      // first sample not yet fed
  double position_s_ = 0.0;   // played so far, from the first sample
  bool playing_ = false;
  double speed_ = 1.0;
  bool state_changed_ = true;
  bool seeked_ = false;       // a frame is due now (the page must see the new position's estimate)
  uint64_t frames_ = 0;
};

}  // namespace imulab::serve
