// Runs a program (no shell) and captures its stdout, stderr and exit code:
// for end-to-end tests of the imulab binary.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace imulab::testing {

struct CommandResult {
  int exit_code = -1;  // 128 + signal when killed
  std::string out;
  std::string err;
  long max_rss_kb = 0;  // the child's peak resident set (wait4's ru_maxrss)
};

// What the child reads on stdin: nothing (/dev/null, the default), or
// `text` through a pipe that is closed after it (end of input) unless
// `keep_open`, which leaves it open until the child exits (a person who
// has not answered yet).
struct StdinInput {
  std::string text;
  bool keep_open = false;
};

// `env` entries "NAME=value" are added to the child's environment. With
// `interrupt_after_ms` > 0 the child gets SIGINT that long after it starts
// (a person pressing Ctrl-C).
CommandResult run_command(const std::vector<std::string>& argv, const std::vector<std::string>& env = {},
                          int interrupt_after_ms = 0, const std::optional<StdinInput>& input = std::nullopt);

std::string imulab_binary();  // the built apps/imulab/imulab

std::vector<std::string> split_lines(const std::string& text);

}  // namespace imulab::testing
