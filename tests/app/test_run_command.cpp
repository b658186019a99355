// run_command (the tests' way of running whole programs): exit status,
// signals, Ctrl-C, stdin, environment, and above all max_rss_kb, which the
// memory bounds of allan, eval broad and study are checked against: it must
// be the child program's own peak resident set, whatever this process holds.
#include <gtest/gtest.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdio>

#include "run_command.hpp"

using imulab::testing::run_command;

namespace {

constexpr long kMiB_kb = 1024;  // ru_maxrss is in KiB

// Anonymous memory written page by page: resident for as long as it lives.
class TouchedMemory {
 public:
  explicit TouchedMemory(size_t mib) : bytes_(mib << 20) {
    p_ = mmap(nullptr, bytes_, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (p_ == MAP_FAILED) return;
    const auto page = static_cast<size_t>(sysconf(_SC_PAGESIZE));
    auto* b = static_cast<volatile char*>(p_);
    for (size_t i = 0; i < bytes_; i += page) b[i] = 1;
  }
  ~TouchedMemory() {
    if (p_ != MAP_FAILED) munmap(p_, bytes_);
  }
  TouchedMemory(const TouchedMemory&) = delete;
  TouchedMemory& operator=(const TouchedMemory&) = delete;
  bool ok() const { return p_ != MAP_FAILED; }

 private:
  size_t bytes_;
  void* p_ = MAP_FAILED;
};

}  // namespace

TEST(RunCommand, PeakMemoryIsTheChildsOwnNotThisProcesss) {
  // This process holds 300 MiB while it runs a program of a megabyte or two.
  // Measured with wait4 on a posix_spawn child this read 300 MiB or more:
  // Linux's exec stores the peak of the memory the child shared (vfork) or
  // copied (fork) from this process into the child's maxrss.
  TouchedMemory held(300);
  ASSERT_TRUE(held.ok());
  const auto tiny = run_command({"true"});
  ASSERT_EQ(tiny.exit_code, 0) << tiny.err;
  EXPECT_GT(tiny.max_rss_kb, 0);
  EXPECT_LT(tiny.max_rss_kb, 16 * kMiB_kb) << "true: peak " << tiny.max_rss_kb << " kB";
  std::printf("true, this process holding 300 MiB: peak %ld kB\n", tiny.max_rss_kb);

  // A child that itself touches 64 MiB peaks at 64 MiB and its few pages.
  const auto big = run_command({IMULAB_TEST_TOUCH_MEMORY_PATH, "64"});
  ASSERT_EQ(big.exit_code, 0) << big.err;
  EXPECT_GE(big.max_rss_kb, 64 * kMiB_kb);
  EXPECT_LT(big.max_rss_kb, (64 + 16) * kMiB_kb) << "touch 64 MiB: peak " << big.max_rss_kb << " kB";
  std::printf("touching 64 MiB: peak %ld kB\n", big.max_rss_kb);
}

TEST(RunCommand, PassesOnExitStatusSignalsStdinAndEnvironment) {
  EXPECT_EQ(run_command({"sh", "-c", "exit 7"}).exit_code, 7);
  EXPECT_EQ(run_command({"sh", "-c", "kill -TERM $$"}).exit_code, 128 + 15);
  const auto echoed = run_command({"sh", "-c", "echo \"$IMULAB_RUN_COMMAND_X\"; echo err >&2"},
                                  {"IMULAB_RUN_COMMAND_X=42"});
  EXPECT_EQ(echoed.exit_code, 0);
  EXPECT_EQ(echoed.out, "42\n");
  EXPECT_EQ(echoed.err, "err\n");
  const auto cat = run_command({"cat"}, {}, 0, imulab::testing::StdinInput{"line one\nline two\n", false});
  EXPECT_EQ(cat.exit_code, 0);
  EXPECT_EQ(cat.out, "line one\nline two\n");
  const auto no_stdin = run_command({"cat"});  // /dev/null: at once end of input
  EXPECT_EQ(no_stdin.exit_code, 0);
  EXPECT_EQ(no_stdin.out, "");
}

TEST(RunCommand, CtrlCReachesTheProgram) {
  // SIGINT after 200 ms ends a 30 s sleep: 128 + SIGINT, long before 30 s.
  const auto r = run_command({"sleep", "30"}, {}, 200);
  EXPECT_EQ(r.exit_code, 128 + 2) << r.err;
  // A program that handles it exits its own way.
  const auto trapped = run_command({"sh", "-c", "trap 'kill $!; echo caught; exit 5' INT; sleep 30 & wait"}, {}, 200);
  EXPECT_EQ(trapped.exit_code, 5) << trapped.err;
  EXPECT_EQ(trapped.out, "caught\n");
}

TEST(RunCommand, AProgramThatCannotStartIsAnError) {
  const auto r = run_command({"/nonexistent/imulab-no-such-program"});
  EXPECT_EQ(r.exit_code, -1);
  EXPECT_EQ(r.err.rfind("spawn failed: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find("No such file"), std::string::npos) << r.err;
}
