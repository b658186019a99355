// Runs a program (no shell) and captures its stdout, stderr, exit code and
// peak memory: for end-to-end tests of the imulab binary. The program runs
// under the small imulab_test_measure (tests/app/measure_child.cpp), which
// passes on its exit status and the Ctrl-C below.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace imulab::testing {

struct CommandResult {
  int exit_code = -1;  // 128 + signal when killed
  std::string out;
  std::string err;
  // The program's own peak resident set in KiB: wait4's ru_maxrss taken by
  // imulab_test_measure, which runs it (measure_child.cpp), so that what
  // this process holds is not counted in.
  long max_rss_kb = 0;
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
