#include "run_command.hpp"

#include <fcntl.h>
#include <poll.h>
#include <spawn.h>
#include <sys/wait.h>
#include <time.h>

#include <csignal>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <sstream>

extern char** environ;

namespace imulab::testing {

namespace {
constexpr int kReportFd = 3;  // where imulab_test_measure writes its one line
}  // namespace

std::string imulab_binary() { return std::string(IMULAB_BINARY_DIR) + "/apps/imulab/imulab"; }

CommandResult run_command(const std::vector<std::string>& argv, const std::vector<std::string>& env,
                          int interrupt_after_ms, const std::optional<StdinInput>& input) {
  CommandResult r;
  int out_pipe[2], err_pipe[2], report_pipe[2], in_pipe[2] = {-1, -1};
  if (pipe2(out_pipe, O_CLOEXEC) != 0 || pipe2(err_pipe, O_CLOEXEC) != 0 || pipe2(report_pipe, O_CLOEXEC) != 0)
    return r;
  if (input && pipe2(in_pipe, O_CLOEXEC) != 0) return r;
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, out_pipe[1], 1);
  posix_spawn_file_actions_adddup2(&actions, err_pipe[1], 2);
  posix_spawn_file_actions_adddup2(&actions, report_pipe[1], kReportFd);
  if (input) {
    posix_spawn_file_actions_adddup2(&actions, in_pipe[0], 0);
  } else {
    posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  }
  std::vector<std::string> env_strings;
  for (char** e = environ; *e != nullptr; ++e) env_strings.emplace_back(*e);
  for (const auto& e : env) env_strings.push_back(e);
  std::vector<char*> envp, args;
  for (auto& e : env_strings) envp.push_back(e.data());
  envp.push_back(nullptr);
  // The program runs under imulab_test_measure (measure_child.cpp), which
  // reports its exit status and its own peak memory on kReportFd.
  std::vector<std::string> argv_copy{IMULAB_TEST_MEASURE_PATH, std::to_string(kReportFd)};
  argv_copy.insert(argv_copy.end(), argv.begin(), argv.end());
  for (auto& a : argv_copy) args.push_back(a.data());
  args.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, args[0], &actions, nullptr, args.data(), envp.data());
  posix_spawn_file_actions_destroy(&actions);
  close(out_pipe[1]);
  close(err_pipe[1]);
  if (input) {
    close(in_pipe[0]);
    // The text fits the pipe's buffer; a child that exits before reading it
    // must not kill the test with SIGPIPE.
    std::signal(SIGPIPE, SIG_IGN);
    if (rc == 0 && !input->text.empty()) {
      [[maybe_unused]] const ssize_t n = write(in_pipe[1], input->text.data(), input->text.size());
    }
    if (!input->keep_open || rc != 0) {
      close(in_pipe[1]);
      in_pipe[1] = -1;
    }
  }
  if (rc != 0) {
    r.err = "spawn failed: " + std::string(std::strerror(rc));
    close(out_pipe[0]);
    close(err_pipe[0]);
    close(report_pipe[0]);
    close(report_pipe[1]);
    return r;
  }
  close(report_pipe[1]);
  pollfd fds[2] = {{out_pipe[0], POLLIN, 0}, {err_pipe[0], POLLIN, 0}};
  int open_fds = 2;
  char buf[4096];
  timespec start{};
  clock_gettime(CLOCK_MONOTONIC, &start);
  bool interrupted = false;
  while (open_fds > 0) {
    int wait_ms = -1;
    if (interrupt_after_ms > 0 && !interrupted) {
      timespec now{};
      clock_gettime(CLOCK_MONOTONIC, &now);
      const long elapsed = (now.tv_sec - start.tv_sec) * 1000 + (now.tv_nsec - start.tv_nsec) / 1'000'000;
      if (elapsed >= interrupt_after_ms) {
        kill(pid, SIGINT);
        interrupted = true;
      } else {
        wait_ms = static_cast<int>(interrupt_after_ms - elapsed);
      }
    }
    const int ready = poll(fds, 2, wait_ms);
    if (ready < 0) break;
    if (ready == 0) continue;
    for (int i = 0; i < 2; ++i) {
      if (fds[i].fd < 0 || fds[i].revents == 0) continue;
      const ssize_t n = read(fds[i].fd, buf, sizeof buf);
      if (n <= 0) {
        close(fds[i].fd);
        fds[i].fd = -1;
        --open_fds;
      } else {
        (i == 0 ? r.out : r.err).append(buf, static_cast<size_t>(n));
      }
    }
  }
  int status = 0;
  waitpid(pid, &status, 0);
  if (in_pipe[1] >= 0) close(in_pipe[1]);
  // Not wait4's ru_maxrss of the helper: that one holds this process's own
  // peak (measure_child.cpp says why).
  std::string report;
  for (ssize_t n; (n = read(report_pipe[0], buf, sizeof buf)) > 0;) report.append(buf, static_cast<size_t>(n));
  close(report_pipe[0]);
  int child_status = 0, spawn_errno = 0;
  long max_rss_kb = 0;
  if (std::sscanf(report.c_str(), "status %d max_rss_kb %ld", &child_status, &max_rss_kb) == 2) {
    status = child_status;
    r.max_rss_kb = max_rss_kb;  // Linux: kilobytes (getrusage(2))
  } else if (std::sscanf(report.c_str(), "spawn_error %d", &spawn_errno) == 1) {
    r.err = "spawn failed: " + std::string(std::strerror(spawn_errno));
    return r;
  } else {
    r.err += "imulab_test_measure reported nothing (" + report + ")";
  }
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return r;
}

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

}  // namespace imulab::testing
