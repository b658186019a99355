// imulab_test_measure REPORT_FD PROGRAM [ARGS...]: runs PROGRAM (PATH
// searched) as its own child, waits for it and writes one line to the
// descriptor REPORT_FD, "status <wait status> max_rss_kb <peak>", or
// "spawn_error <errno>" when PROGRAM could not be started. It exits with
// PROGRAM's exit status (128 + the signal that killed it). SIGINT, SIGTERM,
// SIGHUP and SIGQUIT it receives are passed on to PROGRAM.
//
// Why a program in between (run_command.cpp uses it): a child's ru_maxrss
// (wait4(2)) is its signal_struct's maxrss, and Linux's exec stores there the
// high-water mark of the memory the process had before exec (fs/exec.c,
// exec_mmap: setmax_mm_hiwater_rss). A child made with posix_spawn (vfork)
// had the spawning process's memory until exec, one made with fork a copy of
// it: either way a test process that once held 300 MB would see every
// child it runs peak at 300 MB or more. Run from this small program, PROGRAM
// starts with a fresh signal_struct (maxrss 0, kernel/fork.c copy_signal)
// and an exec from this program's few pages, so the peak reported is
// PROGRAM's own (and this program's ~1 MB at most), as GNU time measures.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>

extern char** environ;

namespace {

volatile sig_atomic_t child_pid = 0;

constexpr int kForwarded[] = {SIGINT, SIGTERM, SIGHUP, SIGQUIT};

void forward(int sig) {
  if (child_pid > 0) kill(child_pid, sig);
}

void report(int fd, const char* line) {
  const size_t n = std::strlen(line);
  for (size_t done = 0; done < n;) {
    const ssize_t w = write(fd, line + done, n - done);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return;
    done += static_cast<size_t>(w);
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s REPORT_FD PROGRAM [ARGS...]\n", argv[0]);
    return 125;
  }
  char* end = nullptr;
  const long report_fd = std::strtol(argv[1], &end, 10);
  if (*end != '\0' || report_fd < 0 || fcntl(static_cast<int>(report_fd), F_SETFD, FD_CLOEXEC) != 0) {
    std::fprintf(stderr, "%s: report descriptor '%s' is not open\n", argv[0], argv[1]);
    return 125;
  }
  const int fd = static_cast<int>(report_fd);

  // The forwarded signals stay blocked until child_pid is set, so one that
  // comes while PROGRAM starts reaches it once it runs; PROGRAM itself
  // starts with the mask and dispositions of the process that ran us.
  sigset_t forwarded, original;
  sigemptyset(&forwarded);
  for (int sig : kForwarded) sigaddset(&forwarded, sig);
  sigprocmask(SIG_BLOCK, &forwarded, &original);
  sigset_t defaults;
  sigemptyset(&defaults);
  for (int sig : kForwarded) {
    struct sigaction old {};
    sigaction(sig, nullptr, &old);
    if (old.sa_handler == SIG_IGN) continue;  // ignored by our parent: left ignored, not forwarded
    sigaddset(&defaults, sig);
    struct sigaction sa {};
    sa.sa_handler = forward;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESTART;
    sigaction(sig, &sa, nullptr);
  }
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setsigmask(&attr, &original);
  posix_spawnattr_setsigdefault(&attr, &defaults);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, argv[2], nullptr, &attr, argv + 2, environ);
  posix_spawnattr_destroy(&attr);
  char line[96];
  if (rc != 0) {
    std::snprintf(line, sizeof line, "spawn_error %d\n", rc);
    report(fd, line);
    return 127;
  }
  child_pid = pid;
  sigprocmask(SIG_SETMASK, &original, nullptr);

  int status = 0;
  struct rusage usage {};
  while (wait4(pid, &status, 0, &usage) < 0) {
    if (errno != EINTR) {
      std::snprintf(line, sizeof line, "wait_error %d\n", errno);
      report(fd, line);
      return 125;
    }
  }
  // ru_maxrss: kilobytes on Linux (getrusage(2)).
  std::snprintf(line, sizeof line, "status %d max_rss_kb %ld\n", status, usage.ru_maxrss);
  report(fd, line);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}
