#include "runtime/realtime.hpp"

#include <sys/mman.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>

namespace imulab::runtime {
namespace {

// Kilobytes of locked memory ("VmLck:" of /proc/self/status, proc(5)), or -1
// when it cannot be read.
long locked_kilobytes() {
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);)
    if (line.rfind("VmLck:", 0) == 0) return std::strtol(line.c_str() + 6, nullptr, 10);
  return -1;
}

class LinuxRealtimeOs final : public RealtimeOs {
 public:
  int get_scheduler(int& policy, int& priority) override {
    const int p = sched_getscheduler(0);
    if (p < 0) return errno;
    sched_param sp{};
    if (sched_getparam(0, &sp) != 0) return errno;
    policy = p;
    priority = sp.sched_priority;
    return 0;
  }
  int set_scheduler(int policy, int priority) override {
    sched_param sp{};
    sp.sched_priority = priority;
    return sched_setscheduler(0, policy, &sp) == 0 ? 0 : errno;
  }
  int lock_memory() override {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) return errno;
    // AddressSanitizer and ThreadSanitizer intercept mlockall as a no-op that
    // returns 0 (their shadow memory cannot be locked): believe the kernel's
    // count of locked pages, not the return value.
    return locked_kilobytes() == 0 ? ENOTSUP : 0;
  }
  int unlock_memory() override { return munlockall() == 0 ? 0 : errno; }
  int get_affinity(cpu_set_t& cpus) override { return sched_getaffinity(0, sizeof cpus, &cpus) == 0 ? 0 : errno; }
  int set_affinity(const cpu_set_t& cpus) override {
    return sched_setaffinity(0, sizeof cpus, &cpus) == 0 ? 0 : errno;
  }
};

// "EPERM (Operation not permitted)".
std::string describe_errno(int e) {
  const char* name = strerrorname_np(e);
  return std::string(name != nullptr ? name : "errno " + std::to_string(e)) + " (" + std::strerror(e) + ")";
}

std::string cpu_list(const std::vector<int>& cpus) {
  std::string s;
  for (size_t i = 0; i < cpus.size(); ++i) s += (i ? "," : "") + std::to_string(cpus[i]);
  return s;
}

// The hint a person needs for each refusal.
const char* fifo_hint(int e) {
  return e == EPERM ? "needs root, CAP_SYS_NICE or RLIMIT_RTPRIO >= the priority, and real-time time in the cgroup"
                    : "kernel refused";
}
const char* memlock_hint(int e) {
  if (e == ENOTSUP)
    return "it returned success but /proc/self/status counts 0 kB locked (a sanitizer build makes mlockall a no-op)";
  return (e == EPERM || e == ENOMEM || e == EAGAIN) ? "needs CAP_IPC_LOCK or a larger RLIMIT_MEMLOCK (ulimit -l)"
                                                    : "kernel refused";
}

}  // namespace

RealtimeOs& linux_realtime_os() {
  static LinuxRealtimeOs os;
  return os;
}

Status validate(const RealtimeRequest& request) {
  if (request.fifo_priority) {
    // SCHED_FIFO priorities are 1..99 on Linux (sched(7));
    // sched_get_priority_min/max say so at run time as well.
    const int lo = sched_get_priority_min(SCHED_FIFO);
    const int hi = sched_get_priority_max(SCHED_FIFO);
    if (*request.fifo_priority < lo || *request.fifo_priority > hi) {
      return make_error(ErrorKind::InvalidArgument, "SCHED_FIFO priority " + std::to_string(*request.fifo_priority) +
                                                        " is outside " + std::to_string(lo) + ".." +
                                                        std::to_string(hi));
    }
  }
  for (int cpu : request.cpus) {
    if (cpu < 0 || cpu >= CPU_SETSIZE) {
      return make_error(ErrorKind::InvalidArgument,
                        "CPU " + std::to_string(cpu) + " is outside 0.." + std::to_string(CPU_SETSIZE - 1));
    }
  }
  return {};
}

Result<RealtimeSession> RealtimeSession::apply(const RealtimeRequest& request, RealtimeOs& os) {
  IMULAB_TRY(validate(request));
  RealtimeSession s(os);
  auto& out = s.outcome_;

  if (!request.cpus.empty()) {
    if (const int e = os.get_affinity(s.previous_cpus_); e != 0) {
      out.warnings.push_back("CPU affinity " + cpu_list(request.cpus) + " not applied: sched_getaffinity failed: " +
                             describe_errno(e));
    } else {
      cpu_set_t want;
      CPU_ZERO(&want);
      for (int cpu : request.cpus) CPU_SET(cpu, &want);
      if (const int e2 = os.set_affinity(want); e2 != 0) {
        out.warnings.push_back("CPU affinity " + cpu_list(request.cpus) + " not applied: " + describe_errno(e2) +
                               "; running on the CPUs allowed before");
      } else {
        out.affinity = true;
      }
    }
  }

  if (request.lock_memory) {
    if (const int e = os.lock_memory(); e != 0) {
      out.warnings.push_back("mlockall(MCL_CURRENT|MCL_FUTURE) not applied: " + describe_errno(e) + ": " +
                             memlock_hint(e) + "; page faults may add latency");
    } else {
      out.memory_locked = true;
    }
  }

  if (request.fifo_priority) {
    const int prio = *request.fifo_priority;
    const std::string what = "SCHED_FIFO priority " + std::to_string(prio);
    if (const int e = os.get_scheduler(s.previous_policy_, s.previous_priority_); e != 0) {
      out.warnings.push_back(what + " not applied: sched_getscheduler failed: " + describe_errno(e));
    } else if (const int e2 = os.set_scheduler(SCHED_FIFO, prio); e2 != 0) {
      out.warnings.push_back(what + " not applied: " + describe_errno(e2) + ": " + fifo_hint(e2) +
                             "; running with the normal scheduler");
    } else {
      out.fifo = true;
    }
  }
  return s;
}

RealtimeSession::RealtimeSession(RealtimeSession&& other) noexcept
    : os_(other.os_),
      outcome_(std::move(other.outcome_)),
      previous_policy_(other.previous_policy_),
      previous_priority_(other.previous_priority_),
      previous_cpus_(other.previous_cpus_),
      restored_(other.restored_) {
  other.restored_ = true;  // the moved-from object puts nothing back
}

RealtimeSession::~RealtimeSession() { restore(); }

std::vector<std::string> RealtimeSession::restore() {
  std::vector<std::string> warnings;
  if (restored_) return warnings;
  restored_ = true;
  // Scheduling first: the thread stops competing with the kernel's own
  // threads before anything else happens.
  if (outcome_.fifo) {
    if (const int e = os_->set_scheduler(previous_policy_, previous_priority_); e != 0)
      warnings.push_back("could not restore the previous scheduling policy: " + describe_errno(e));
  }
  if (outcome_.memory_locked) {
    if (const int e = os_->unlock_memory(); e != 0) warnings.push_back("munlockall failed: " + describe_errno(e));
  }
  if (outcome_.affinity) {
    if (const int e = os_->set_affinity(previous_cpus_); e != 0)
      warnings.push_back("could not restore the previous CPU affinity: " + describe_errno(e));
  }
  return warnings;
}

}  // namespace imulab::runtime
