// One client's outgoing frames: bounded in frames and in bytes. A client
// that reads slower than frames are made loses the oldest ones (counted);
// the producer never waits and the memory a client can hold is fixed
// (issue 7: "a slow client loses frames, it never grows memory or stalls
// acquisition"). Not thread-safe by itself: the server guards it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <string>

namespace imulab::serve {

using Frame = std::shared_ptr<const std::string>;  // one WebSocket text message, shared by every client

struct QueueLimits {
  std::size_t max_frames = 64;          // ~1.3 s of frames at 50 per second
  std::size_t max_bytes = 512 * 1024;   // and never more than this many bytes of them
};

class FrameQueue {
 public:
  explicit FrameQueue(QueueLimits limits = {}) : limits_(limits) {}
  // Appends, dropping the oldest frames until both limits hold. A frame
  // larger than max_bytes alone is dropped itself (counted).
  void push(Frame f);
  // The oldest frame, or null when empty.
  Frame pop();
  bool empty() const { return frames_.empty(); }
  std::size_t size() const { return frames_.size(); }
  std::size_t bytes() const { return bytes_; }
  uint64_t dropped() const { return dropped_; }
  const QueueLimits& limits() const { return limits_; }

 private:
  QueueLimits limits_;
  std::deque<Frame> frames_;
  std::size_t bytes_ = 0;
  uint64_t dropped_ = 0;
};

}  // namespace imulab::serve
