// Stdin line by line for the guided procedures (calibrate --guided, study
// --guided / on hardware): a prompt on stderr, Enter on stdin, never
// blocking past a Ctrl-C (poll with a timeout; the stop flag is set by
// runtime::ScopedStopSignals), the end of input told apart.
#pragma once

#include <poll.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <string>

#include "runtime/stop_signal.hpp"

namespace imulab::app {

class Console {
 public:
  enum class Answer { Enter, Stop, EndOfInput };
  // `prefix`: "imulab calibrate", "imulab study": starts every line said.
  explicit Console(std::string prefix) : prefix_(std::move(prefix)) {}
  void say(const std::string& line) const { std::fprintf(stderr, "%s: %s\n", prefix_.c_str(), line.c_str()); }
  Answer wait_enter(const std::string& prompt) {
    say(prompt);
    for (;;) {
      if (runtime::stop_requested()) return Answer::Stop;
      if (take_line()) return Answer::Enter;
      if (eof_) return Answer::EndOfInput;
      fill(100);
    }
  }
  // A line typed meanwhile (consumed); never blocks. The end of input is not one.
  bool enter_pending() {
    fill(0);
    return take_line();
  }

 private:
  bool take_line() {
    const auto nl = buffer_.find('\n');
    if (nl == std::string::npos) return false;
    buffer_.erase(0, nl + 1);
    return true;
  }
  void fill(int timeout_ms) {
    if (eof_) return;
    pollfd p{STDIN_FILENO, POLLIN, 0};
    if (poll(&p, 1, timeout_ms) <= 0) return;  // nothing yet, or EINTR (Ctrl-C: the caller looks at the flag)
    char buf[256];
    const ssize_t n = read(STDIN_FILENO, buf, sizeof buf);
    if (n > 0) {
      buffer_.append(buf, static_cast<size_t>(n));
    } else if (n == 0 || errno != EINTR) {
      eof_ = true;
    }
  }
  std::string prefix_;
  std::string buffer_;
  bool eof_ = false;
};

}  // namespace imulab::app
