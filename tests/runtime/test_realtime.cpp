// Real-time options: each granted or refused with one line of warning; the
// previous state comes back. The refusals are driven through an injected
// RealtimeOs (deterministic), through a child process that gave up root,
// and the real calls are tried on this machine without leaving the test
// process in SCHED_FIFO.
#include <gtest/gtest.h>

#include <sched.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <string>
#include <vector>

#include "runtime/periodic_executor.hpp"
#include "runtime/realtime.hpp"

using namespace imulab;
using namespace imulab::runtime;

namespace {

// Records every call; answers with the errno it is told to.
class FakeOs final : public RealtimeOs {
 public:
  int sched_errno = 0, lock_errno = 0, affinity_errno = 0;
  int policy = SCHED_OTHER, priority = 0;
  bool locked = false;
  cpu_set_t cpus{};
  std::vector<std::string> calls;

  FakeOs() {
    CPU_ZERO(&cpus);
    CPU_SET(0, &cpus);
    CPU_SET(1, &cpus);
  }
  int get_scheduler(int& p, int& prio) override {
    p = policy;
    prio = priority;
    return 0;
  }
  int set_scheduler(int p, int prio) override {
    calls.push_back("set_scheduler " + std::to_string(p) + " " + std::to_string(prio));
    if (sched_errno != 0 && p == SCHED_FIFO) return sched_errno;
    policy = p;
    priority = prio;
    return 0;
  }
  int lock_memory() override {
    calls.push_back("mlockall");
    if (lock_errno != 0) return lock_errno;
    locked = true;
    return 0;
  }
  int unlock_memory() override {
    calls.push_back("munlockall");
    locked = false;
    return 0;
  }
  int get_affinity(cpu_set_t& c) override {
    c = cpus;
    return 0;
  }
  int set_affinity(const cpu_set_t& c) override {
    calls.push_back("set_affinity " + std::to_string(CPU_COUNT(&c)));
    if (affinity_errno != 0 && CPU_COUNT(&c) == 1) return affinity_errno;
    cpus = c;
    return 0;
  }
};

RealtimeRequest everything() {
  RealtimeRequest r;
  r.fifo_priority = 50;
  r.lock_memory = true;
  r.cpus = {1};
  return r;
}

bool one_line(const std::string& s) { return !s.empty() && s.find('\n') == std::string::npos; }

}  // namespace

TEST(Realtime, GrantedRequestsAreAppliedAndRestoreBringsBackThePreviousState) {
  FakeOs os;
  {
    auto s = RealtimeSession::apply(everything(), os);
    ASSERT_TRUE(s.ok());
    EXPECT_TRUE(s->outcome().fifo);
    EXPECT_TRUE(s->outcome().memory_locked);
    EXPECT_TRUE(s->outcome().affinity);
    EXPECT_TRUE(s->outcome().warnings.empty());
    EXPECT_EQ(os.policy, SCHED_FIFO);
    EXPECT_EQ(os.priority, 50);
    EXPECT_TRUE(os.locked);
    EXPECT_TRUE(CPU_ISSET(1, &os.cpus));
    EXPECT_FALSE(CPU_ISSET(0, &os.cpus));
  }  // destruction restores
  EXPECT_EQ(os.policy, SCHED_OTHER);
  EXPECT_EQ(os.priority, 0);
  EXPECT_FALSE(os.locked);
  EXPECT_TRUE(CPU_ISSET(0, &os.cpus) && CPU_ISSET(1, &os.cpus));
}

TEST(Realtime, EachRefusalIsOneWarningLineAndTheRestStillApplies) {
  FakeOs os;
  os.sched_errno = EPERM;
  os.lock_errno = ENOMEM;
  auto s = RealtimeSession::apply(everything(), os);
  ASSERT_TRUE(s.ok());
  const auto& out = s->outcome();
  EXPECT_FALSE(out.fifo);
  EXPECT_FALSE(out.memory_locked);
  EXPECT_TRUE(out.affinity);
  ASSERT_EQ(out.warnings.size(), 2u);
  for (const auto& w : out.warnings) EXPECT_TRUE(one_line(w)) << w;
  EXPECT_NE(out.warnings[0].find("mlockall(MCL_CURRENT|MCL_FUTURE) not applied: ENOMEM"), std::string::npos)
      << out.warnings[0];
  EXPECT_NE(out.warnings[1].find("SCHED_FIFO priority 50 not applied: EPERM (Operation not permitted)"),
            std::string::npos)
      << out.warnings[1];
  EXPECT_EQ(os.policy, SCHED_OTHER);
  // Restore puts back only what was granted.
  os.calls.clear();
  EXPECT_TRUE(s->restore().empty());
  EXPECT_EQ(os.calls, (std::vector<std::string>{"set_affinity 2"}));
  EXPECT_TRUE(s->restore().empty());  // twice is harmless
  EXPECT_EQ(os.calls.size(), 1u);
}

TEST(Realtime, AnAffinityRefusalIsAWarning) {
  FakeOs os;
  os.affinity_errno = EINVAL;
  RealtimeRequest r;
  r.cpus = {1};
  auto s = RealtimeSession::apply(r, os);
  ASSERT_TRUE(s.ok());
  ASSERT_EQ(s->outcome().warnings.size(), 1u);
  EXPECT_NE(s->outcome().warnings[0].find("CPU affinity 1 not applied: EINVAL"), std::string::npos);
  EXPECT_FALSE(s->outcome().affinity);
}

TEST(Realtime, NothingRequestedNothingCalled) {
  FakeOs os;
  auto s = RealtimeSession::apply(RealtimeRequest{}, os);
  ASSERT_TRUE(s.ok());
  EXPECT_TRUE(os.calls.empty());
  EXPECT_TRUE(s->outcome().warnings.empty());
}

TEST(Realtime, ImpossibleRequestsAreErrorsNotWarnings) {
  RealtimeRequest r;
  r.fifo_priority = 100;
  EXPECT_EQ(validate(r).error().kind, ErrorKind::InvalidArgument);
  EXPECT_NE(validate(r).error().message.find("outside 1..99"), std::string::npos);
  r.fifo_priority = 99;
  EXPECT_TRUE(validate(r).ok());
  r.cpus = {-1};
  EXPECT_FALSE(validate(r).ok());
  r.cpus = {CPU_SETSIZE};
  EXPECT_FALSE(validate(r).ok());
}

TEST(Realtime, TheExecutorReportsTheWarningsAndRestoresBeforeFinalise) {
  FakeOs os;
  os.sched_errno = EPERM;
  VirtualClock clock;
  ExecutorConfig cfg;
  cfg.period = Nanos(1'000'000);
  cfg.max_cycles = 3;
  cfg.realtime = everything();
  PeriodicExecutor ex(clock, cfg, &os);
  bool locked_during_cycles = false, locked_at_finalise = true;
  FunctionTask task({}, [&](const CycleInfo&) {
    locked_during_cycles = os.locked;
    return CycleAction::Continue;
  }, [&] { locked_at_finalise = os.locked; });
  auto r = ex.run(task);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(locked_during_cycles);
  EXPECT_FALSE(locked_at_finalise);
  EXPECT_FALSE(r->realtime.fifo);
  EXPECT_TRUE(r->realtime.memory_locked);
  ASSERT_EQ(r->realtime.warnings.size(), 1u);
  EXPECT_NE(to_text(*r).find("warning: SCHED_FIFO priority 50 not applied"), std::string::npos);
}

// A service runs until stopped: what was granted is told before the first
// cycle, not only in the end summary.
TEST(Realtime, TheExecutorTellsTheOutcomeBeforeTheFirstCycle) {
  FakeOs os;
  os.lock_errno = ENOMEM;
  VirtualClock clock;
  ExecutorConfig cfg;
  cfg.period = Nanos(1'000'000);
  cfg.max_cycles = 2;
  cfg.realtime = everything();
  int calls = 0, cycles_before = -1;
  int cycles = 0;
  RealtimeOutcome told;
  cfg.on_realtime = [&](const RealtimeOutcome& o) {
    ++calls;
    cycles_before = cycles;
    told = o;
  };
  PeriodicExecutor ex(clock, cfg, &os);
  FunctionTask task({}, [&](const CycleInfo&) {
    ++cycles;
    return CycleAction::Continue;
  }, {});
  auto r = ex.run(task);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(calls, 1);
  EXPECT_EQ(cycles_before, 0);
  EXPECT_TRUE(told.fifo);
  EXPECT_FALSE(told.memory_locked);
  ASSERT_EQ(told.warnings.size(), 1u);
  EXPECT_NE(told.warnings[0].find("mlockall"), std::string::npos) << told.warnings[0];
  EXPECT_EQ(told.warnings, r->realtime.warnings);  // the same lines the summary ends with

  cfg.realtime = {};  // nothing asked: nothing told
  calls = 0;
  PeriodicExecutor plain(clock, cfg, &os);
  ASSERT_TRUE(plain.run(task).ok());
  EXPECT_EQ(calls, 0);
}

TEST(Realtime, OnThisMachineEachRequestIsGrantedOrWarnedAndThePolicyComesBack) {
  const int policy_before = sched_getscheduler(0);
  cpu_set_t cpus_before;
  ASSERT_EQ(sched_getaffinity(0, sizeof cpus_before, &cpus_before), 0);
  RealtimeRequest r;
  r.fifo_priority = 10;
  r.lock_memory = true;
  r.cpus = {0};
  {
    auto s = RealtimeSession::apply(r);
    ASSERT_TRUE(s.ok());
    const auto& out = s->outcome();
    // Granted, or exactly one warning for it.
    const size_t refused = (out.fifo ? 0 : 1) + (out.memory_locked ? 0 : 1) + (out.affinity ? 0 : 1);
    EXPECT_EQ(out.warnings.size(), refused);
    if (out.fifo) {
      EXPECT_EQ(sched_getscheduler(0), SCHED_FIFO);
      sched_param p{};
      ASSERT_EQ(sched_getparam(0, &p), 0);
      EXPECT_EQ(p.sched_priority, 10);
    }
    if (out.affinity) {
      cpu_set_t now;
      ASSERT_EQ(sched_getaffinity(0, sizeof now, &now), 0);
      EXPECT_EQ(CPU_COUNT(&now), 1);
      EXPECT_TRUE(CPU_ISSET(0, &now));
    }
    for (const auto& w : out.warnings) std::printf("warning on this machine: %s\n", w.c_str());
    std::printf("granted: SCHED_FIFO %d, mlockall %d, affinity %d\n", out.fifo, out.memory_locked, out.affinity);
    EXPECT_TRUE(s->restore().empty());
  }
  EXPECT_EQ(sched_getscheduler(0), policy_before);
  cpu_set_t cpus_after;
  ASSERT_EQ(sched_getaffinity(0, sizeof cpus_after, &cpus_after), 0);
  EXPECT_TRUE(CPU_EQUAL(&cpus_before, &cpus_after));
}

TEST(Realtime, AnUnprivilegedProcessGetsWarningsNotErrors) {
  // A child gives up what would let it: RLIMIT_RTPRIO and RLIMIT_MEMLOCK
  // to 0, then root (to nobody, which drops every capability).
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    rlimit zero{0, 0};
    setrlimit(RLIMIT_RTPRIO, &zero);
    setrlimit(RLIMIT_MEMLOCK, &zero);
    if (geteuid() == 0 && (setgid(65534) != 0 || setuid(65534) != 0)) _exit(20);
    RealtimeRequest r;
    r.fifo_priority = 10;
    r.lock_memory = true;
    auto s = RealtimeSession::apply(r);
    if (!s.ok()) _exit(21);
    const auto& out = s->outcome();
    int code = 0;
    if (!out.fifo && sched_getscheduler(0) != SCHED_FIFO) code |= 1;
    if (!out.memory_locked) code |= 2;
    if (out.warnings.size() == 2 && out.warnings[0].find("mlockall") == 0 &&
        out.warnings[1].find("SCHED_FIFO priority 10 not applied: EPERM") == 0)
      code |= 4;
    _exit(code);
  }
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 7) << "1: SCHED_FIFO refused, 2: mlockall refused, 4: both warned";
}
