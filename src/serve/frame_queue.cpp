#include "serve/frame_queue.hpp"

namespace imulab::serve {

void FrameQueue::push(Frame f) {
  if (!f) return;
  if (f->size() > limits_.max_bytes) {
    ++dropped_;
    return;
  }
  bytes_ += f->size();
  frames_.push_back(std::move(f));
  while (frames_.size() > limits_.max_frames || bytes_ > limits_.max_bytes) {
    bytes_ -= frames_.front()->size();
    frames_.pop_front();
    ++dropped_;
  }
}

Frame FrameQueue::pop() {
  if (frames_.empty()) return nullptr;
  Frame f = std::move(frames_.front());
  frames_.pop_front();
  bytes_ -= f->size();
  return f;
}

}  // namespace imulab::serve
