// libimulab_preload.so: LD_PRELOAD it and any unmodified program (i2c-tools,
// smbus2, imulab's own LinuxI2cDev backend) finds an emulated sensor stick
// on /dev/i2c-1.
//
// The libc entry points that reach a device node are interposed; every
// other path and fd goes straight to the next definition (dlsym RTLD_NEXT).
// An open of /dev/i2c-1 (or /dev/i2c/1, which i2c-tools tries first) returns
// a real descriptor from memfd_create, so it can never collide with another
// fd, and records it in a table fd -> EmulatedI2cDevFile. ioctl/read/write on
// a recorded fd are answered by the emulation, everything else is passed on.
//
// Environment:
//   IMULAB_EMULATE_CONFIG  TOML text of the stick (sim::parse_stick_config);
//                          empty or unset: StickConfig{}.
//   IMULAB_EMULATE_TRACE   file to append one line per I2C transfer to
//                          (bus::format_trace).
//
// The stick is built on the first open of the served path, once per
// process; a program that never touches I2C never builds one. It runs on
// the real monotonic clock, because an unmodified program polls in wall
// time.
//
// No C++ exception may leave an interposer (the callers are C); each one
// catches everything and reports an errno.
#undef _FORTIFY_SOURCE  // the interposers must be real functions, not fortify inline wrappers

#include <dlfcn.h>
#include <fcntl.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/xattr.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <climits>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <memory>
#include <mutex>
#include <new>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>

#include "bus/trace_bus.hpp"
#include "core/time.hpp"
#include "preload/emulated_i2c_dev.hpp"
#include "sim/stick.hpp"

// The fortified variants glibc's headers declare only under _FORTIFY_SOURCE
// (bits/fcntl2.h); a program built with it calls these instead of open().
extern "C" {
int __open_2(const char* path, int flags);
int __open64_2(const char* path, int flags);
int __openat_2(int dirfd, const char* path, int flags);
int __openat64_2(int dirfd, const char* path, int flags);
}

namespace imulab::preload {
namespace {

// ---------------------------------------------------------------- real calls

template <class Fn>
Fn next_symbol(const char* name) {
  return reinterpret_cast<Fn>(dlsym(RTLD_NEXT, name));
}

// One resolved pointer per interposed function, looked up on first use.
#define IMULAB_REAL(fn)                                                                  \
  static const auto real_##fn = ::imulab::preload::next_symbol<decltype(&::fn)>(#fn); \
  if (real_##fn == nullptr) {                                                          \
    errno = ENOSYS;                                                                    \
    return -1;                                                                         \
  }

// ---------------------------------------------------------------- paths

// i2c-dev minor 1 on char major 89 (Documentation/admin-guide/devices.txt).
constexpr unsigned kI2cDevMajor = 89;
constexpr unsigned kBusNumber = 1;

// Lexical normalisation: repeated slashes, "." and ".." (the served paths
// contain no symlinks to honour).
std::string normalise(std::string_view path) {
  std::string out;
  size_t i = 0;
  while (i < path.size()) {
    while (i < path.size() && path[i] == '/') ++i;
    size_t j = i;
    while (j < path.size() && path[j] != '/') ++j;
    std::string_view part = path.substr(i, j - i);
    if (part.empty() || part == ".") {
    } else if (part == "..") {
      const size_t slash = out.rfind('/');
      out.erase(slash == std::string::npos ? 0 : slash);
    } else {
      out += '/';
      out += part;
    }
    i = j;
  }
  return out.empty() ? "/" : out;
}

bool is_served_name(const std::string& absolute) {
  // Only the node a Raspberry Pi has: i2c-tools try /dev/i2c/1 first, get
  // ENOENT and fall back to /dev/i2c-1, as on the Pi.
  return absolute == "/dev/i2c-1";
}

// True when `path` (relative to `dirfd` as for openat) names the emulated
// adapter. errno is left as it was: this runs before every open().
bool is_served_path(int dirfd, const char* path) noexcept {
  if (path == nullptr || std::strstr(path, "i2c") == nullptr) return false;  // the cheap common case
  const int saved = errno;
  bool served = false;
  try {
    if (path[0] == '/') {
      served = is_served_name(normalise(path));
    } else {
      char base[PATH_MAX];
      bool have_base = false;
      if (dirfd == AT_FDCWD) {
        have_base = ::getcwd(base, sizeof base) != nullptr;
      } else {
        char link[64];
        std::snprintf(link, sizeof link, "/proc/self/fd/%d", dirfd);
        const ssize_t n = ::readlink(link, base, sizeof base - 1);
        if (n > 0) {
          base[n] = '\0';
          have_base = true;
        }
      }
      if (have_base) served = is_served_name(normalise(std::string(base) + "/" + path));
    }
  } catch (...) {
    served = false;  // out of memory: not ours, let the real call answer
  }
  errno = saved;
  return served;
}

// What stat() of the node says: a character device, rw for owner and group
// (udev's rule on Raspberry Pi OS gives group i2c 0660).
void fill_device_stat(struct stat* st) {
  std::memset(st, 0, sizeof *st);
  st->st_mode = S_IFCHR | 0660;
  st->st_nlink = 1;
  st->st_rdev = makedev(kI2cDevMajor, kBusNumber);
  st->st_dev = makedev(0, 5);  // devtmpfs
  st->st_ino = 0x1c2d;         // any stable number
  st->st_blksize = 4096;
  timespec now{};
  clock_gettime(CLOCK_REALTIME, &now);
  st->st_atim = st->st_mtim = st->st_ctim = now;
}

// The same for statx() (coreutils' ls and stat use it).
void fill_device_statx(struct statx* stx) {
  struct stat st;
  fill_device_stat(&st);
  std::memset(stx, 0, sizeof *stx);
  stx->stx_mask = STATX_BASIC_STATS;
  stx->stx_blksize = static_cast<uint32_t>(st.st_blksize);
  stx->stx_nlink = static_cast<uint32_t>(st.st_nlink);
  stx->stx_mode = static_cast<uint16_t>(st.st_mode);
  stx->stx_ino = st.st_ino;
  stx->stx_rdev_major = kI2cDevMajor;
  stx->stx_rdev_minor = kBusNumber;
  stx->stx_dev_major = major(st.st_dev);
  stx->stx_dev_minor = minor(st.st_dev);
  for (statx_timestamp* t : {&stx->stx_atime, &stx->stx_mtime, &stx->stx_ctime}) {
    t->tv_sec = st.st_mtim.tv_sec;
    t->tv_nsec = static_cast<uint32_t>(st.st_mtim.tv_nsec);
  }
}

// A served fd is a memfd (a regular file) underneath: fstat() of it shows
// the device instead, keeping the memfd's own identity fields.
void make_device_stat(struct stat* st) {
  st->st_mode = S_IFCHR | 0660;
  st->st_rdev = makedev(kI2cDevMajor, kBusNumber);
  st->st_size = 0;
  st->st_blocks = 0;
}

// ---------------------------------------------------------------- the stick

class Emulation {
 public:
  // The bus every served fd talks to, built on first call. nullptr with
  // errno set if the configuration (or the trace file) is unusable; that
  // failure is reported on stderr once and remembered.
  bus::I2cBus* bus() {
    std::lock_guard lock(mutex_);
    if (!attempted_) {
      attempted_ = true;
      failure_errno_ = build();
    }
    if (failure_errno_ != 0) {
      errno = failure_errno_;
      return nullptr;
    }
    return top_;
  }

 private:
  int build() {
    try {
      const char* text = std::getenv("IMULAB_EMULATE_CONFIG");
      sim::StickConfig config;
      if (text != nullptr && *text != '\0') {
        Result<sim::StickConfig> parsed = sim::parse_stick_config(text, "IMULAB_EMULATE_CONFIG");
        if (!parsed) {
          std::fprintf(stderr, "imulab-emulate: %s\n", parsed.error().to_string().c_str());
          return EINVAL;
        }
        config = std::move(parsed).value();
      }
      // The chips power on now (start-up times, warm-up), not at boot.
      clock_ = MonotonicClock::since_now();
      stick_ = std::make_unique<sim::EmulatedStick>(config, clock_);
      top_ = &stick_->bus();
      const char* trace = std::getenv("IMULAB_EMULATE_TRACE");
      if (trace != nullptr && *trace != '\0') {
        static const auto real_open = next_symbol<decltype(&::open)>("open");
        const int fd = real_open == nullptr ? -1 : real_open(trace, O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
        if (fd < 0) {
          const int err = real_open == nullptr ? ENOSYS : errno;
          std::fprintf(stderr, "imulab-emulate: cannot open IMULAB_EMULATE_TRACE file %s: %s\n", trace,
                       std::strerror(err));
          return err;
        }
        // One write() per line on an O_APPEND fd: lines from several
        // processes sharing the file do not interleave.
        trace_ = std::make_unique<bus::TraceBus>(*top_, clock_, [fd](const bus::TraceEntry& e) {
          static const auto real_write = next_symbol<decltype(&::write)>("write");
          const std::string line = bus::format_trace(e) + "\n";
          if (real_write != nullptr) (void)!real_write(fd, line.data(), line.size());
        });
        top_ = trace_.get();
      }
      return 0;
    } catch (const std::bad_alloc&) {
      std::fprintf(stderr, "imulab-emulate: out of memory building the emulated stick\n");
      return ENOMEM;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "imulab-emulate: %s\n", e.what());
      return EIO;
    } catch (...) {
      std::fprintf(stderr, "imulab-emulate: unknown error building the emulated stick\n");
      return EIO;
    }
  }

  std::mutex mutex_;
  bool attempted_ = false;
  int failure_errno_ = 0;
  MonotonicClock clock_;
  std::unique_ptr<sim::EmulatedStick> stick_;
  std::unique_ptr<bus::TraceBus> trace_;
  bus::I2cBus* top_ = nullptr;
};

// Never destroyed: atexit handlers and other threads may still close() or
// ioctl() while static destructors run.
Emulation& emulation() {
  static Emulation* e = new Emulation;
  return *e;
}

// ---------------------------------------------------------------- fd table

struct ServedFile {
  std::shared_ptr<EmulatedI2cDevFile> file;
  // The memfd's identity: a stale entry (its fd closed behind our back, by
  // close_range() or a raw syscall, and the number reused) must not capture
  // an unrelated file. Each memfd has its own inode.
  dev_t dev;
  ino_t ino;
};

class FdTable {
 public:
  void insert(int fd, ServedFile f) {
    std::lock_guard lock(mutex_);
    files_[fd] = std::move(f);
    count_.store(files_.size(), std::memory_order_release);
  }
  void erase(int fd) {
    std::lock_guard lock(mutex_);
    files_.erase(fd);
    count_.store(files_.size(), std::memory_order_release);
  }
  // The emulated file behind `fd`, or nullptr (pass the call on). Lock-free
  // when nothing is served, which is every call in most programs.
  std::shared_ptr<EmulatedI2cDevFile> find(int fd) {
    if (count_.load(std::memory_order_acquire) == 0) return nullptr;
    ServedFile f;
    {
      std::lock_guard lock(mutex_);
      auto it = files_.find(fd);
      if (it == files_.end()) return nullptr;
      f = it->second;
    }
    static const auto real_fstat = next_symbol<decltype(&::fstat)>("fstat");
    struct stat st {};
    const int saved = errno;
    const bool same = real_fstat != nullptr && real_fstat(fd, &st) == 0 && st.st_dev == f.dev && st.st_ino == f.ino;
    errno = saved;
    if (!same) {
      erase(fd);
      return nullptr;
    }
    return f.file;
  }
  // dup()/dup2(): the new number shares the open file (and so its slave
  // address), as a duplicated descriptor shares the kernel's struct file.
  void duplicate(int from, int to) {
    std::lock_guard lock(mutex_);
    auto it = files_.find(from);
    if (it == files_.end()) {
      files_.erase(to);
    } else {
      files_[to] = it->second;
    }
    count_.store(files_.size(), std::memory_order_release);
  }
  bool empty() const { return count_.load(std::memory_order_acquire) == 0; }

 private:
  std::mutex mutex_;
  std::unordered_map<int, ServedFile> files_;
  std::atomic<size_t> count_{0};
};

FdTable& table() {
  static FdTable* t = new FdTable;
  return *t;
}

// Runs `answer` (an interposer's reply, a libc-style return value) so that
// no exception reaches the C caller: out of memory is ENOMEM, anything else EIO.
template <class Answer>
auto without_exceptions(Answer&& answer) noexcept -> decltype(answer()) {
  try {
    return answer();
  } catch (const std::bad_alloc&) {
    errno = ENOMEM;
    return -1;
  } catch (...) {
    errno = EIO;
    return -1;
  }
}

// open() of the served path: the emulated stick behind a fresh memfd.
int open_served(int flags) noexcept {
  return without_exceptions([flags]() -> int {
    if (flags & O_DIRECTORY) {
      errno = ENOTDIR;
      return -1;
    }
    if ((flags & O_CREAT) && (flags & O_EXCL)) {
      errno = EEXIST;
      return -1;
    }
    bus::I2cBus* bus = emulation().bus();
    if (bus == nullptr) return -1;  // errno set, message printed once
    const int fd = ::memfd_create("imulab-i2c-1", (flags & O_CLOEXEC) ? MFD_CLOEXEC : 0u);
    if (fd < 0) return -1;
    static const auto real_fstat = next_symbol<decltype(&::fstat)>("fstat");
    struct stat st {};
    if (real_fstat == nullptr || real_fstat(fd, &st) != 0) {
      const int err = errno;
      static const auto real_close = next_symbol<decltype(&::close)>("close");
      if (real_close != nullptr) real_close(fd);
      errno = err;
      return -1;
    }
    table().insert(fd, ServedFile{std::make_shared<EmulatedI2cDevFile>(*bus, flags & O_ACCMODE), st.st_dev, st.st_ino});
    return fd;
  });
}

// Turns an EmulatedI2cDevFile result (>= 0 or -errno) into the libc one.
long syscall_result(long rc) {
  if (rc < 0) {
    errno = static_cast<int>(-rc);
    return -1;
  }
  return rc;
}

// ioctl/read/write: when `fd` is served, the emulated file's answer
// `call(file)` as libc returns it; nullopt when it is not (pass the call on).
template <class Call>
std::optional<long> serve_fd(int fd, Call&& call) noexcept {
  return without_exceptions([&]() -> std::optional<long> {
    if (auto file = table().find(fd)) return syscall_result(call(*file));
    return std::nullopt;
  });
}

bool is_served_fd(int fd) noexcept {
  try {
    return table().find(fd) != nullptr;
  } catch (...) {
    return false;
  }
}

// dup()/dup2()/dup3() made `to` another number for `from`'s open file.
void note_duplicate(int from, int to) noexcept {
  if (table().empty()) return;
  try {
    table().duplicate(from, to);
  } catch (...) {
  }
}

bool open_needs_mode(int flags) { return (flags & O_CREAT) != 0 || (flags & O_TMPFILE) == O_TMPFILE; }

// open()'s mode argument, passed only when the flags create a file (reading
// an absent variadic argument is undefined). va_start has to run in the
// variadic function itself, hence a macro; it declares `mode_t var`.
#define IMULAB_OPEN_MODE(var, flags) \
  mode_t var = 0;                    \
  if (open_needs_mode(flags)) {      \
    va_list ap;                      \
    va_start(ap, flags);             \
    var = va_arg(ap, mode_t);        \
    va_end(ap);                      \
  }

bool stat_served_path(int dirfd, const char* path, struct stat* st) {
  if (!is_served_path(dirfd, path)) return false;
  fill_device_stat(st);
  return true;
}

// ioctls the VFS answers for every file before the driver sees them
// (fs/ioctl.c do_vfs_ioctl): these go to the memfd.
bool is_vfs_ioctl(unsigned long request) {
  return request == FIOCLEX || request == FIONCLEX || request == FIONBIO || request == FIOASYNC;
}

}  // namespace
}  // namespace imulab::preload

using imulab::preload::is_served_fd;
using imulab::preload::is_served_path;
using imulab::preload::note_duplicate;
using imulab::preload::open_needs_mode;
using imulab::preload::open_served;
using imulab::preload::serve_fd;
using imulab::preload::table;

// ---------------------------------------------------------------- open family

// The library is built with hidden visibility; only these entry points are
// exported (and exports.map keeps everything else local).
#pragma GCC visibility push(default)
extern "C" {

int open(const char* path, int flags, ...) {
  IMULAB_OPEN_MODE(mode, flags);
  if (is_served_path(AT_FDCWD, path)) return open_served(flags);
  IMULAB_REAL(open);
  return real_open(path, flags, mode);
}

int open64(const char* path, int flags, ...) {
  IMULAB_OPEN_MODE(mode, flags);
  if (is_served_path(AT_FDCWD, path)) return open_served(flags);
  IMULAB_REAL(open64);
  return real_open64(path, flags, mode);
}

int openat(int dirfd, const char* path, int flags, ...) {
  IMULAB_OPEN_MODE(mode, flags);
  if (is_served_path(dirfd, path)) return open_served(flags);
  IMULAB_REAL(openat);
  return real_openat(dirfd, path, flags, mode);
}

int openat64(int dirfd, const char* path, int flags, ...) {
  IMULAB_OPEN_MODE(mode, flags);
  if (is_served_path(dirfd, path)) return open_served(flags);
  IMULAB_REAL(openat64);
  return real_openat64(dirfd, path, flags, mode);
}

int __open_2(const char* path, int flags) {
  if (is_served_path(AT_FDCWD, path)) return open_served(flags);
  IMULAB_REAL(__open_2);
  return real___open_2(path, flags);
}

int __open64_2(const char* path, int flags) {
  if (is_served_path(AT_FDCWD, path)) return open_served(flags);
  IMULAB_REAL(__open64_2);
  return real___open64_2(path, flags);
}

int __openat_2(int dirfd, const char* path, int flags) {
  if (is_served_path(dirfd, path)) return open_served(flags);
  IMULAB_REAL(__openat_2);
  return real___openat_2(dirfd, path, flags);
}

int __openat64_2(int dirfd, const char* path, int flags) {
  if (is_served_path(dirfd, path)) return open_served(flags);
  IMULAB_REAL(__openat64_2);
  return real___openat64_2(dirfd, path, flags);
}

// ---------------------------------------------------------------- fd calls

int close(int fd) {
  IMULAB_REAL(close);
  try {
    if (!table().empty()) table().erase(fd);
  } catch (...) {
  }
  return real_close(fd);
}

int dup(int fd) noexcept {
  IMULAB_REAL(dup);
  const int nfd = real_dup(fd);
  if (nfd >= 0) note_duplicate(fd, nfd);
  return nfd;
}

int dup2(int fd, int fd2) noexcept {
  IMULAB_REAL(dup2);
  const int rc = real_dup2(fd, fd2);
  if (rc >= 0 && fd != fd2) note_duplicate(fd, fd2);
  return rc;
}

int dup3(int fd, int fd2, int flags) noexcept {
  IMULAB_REAL(dup3);
  const int rc = real_dup3(fd, fd2, flags);
  if (rc >= 0) note_duplicate(fd, fd2);
  return rc;
}

int ioctl(int fd, unsigned long request, ...) noexcept {
  // glibc's own ioctl() takes the third argument as a pointer-sized word
  // whatever it is; so does the kernel.
  va_list ap;
  va_start(ap, request);
  void* arg = va_arg(ap, void*);
  va_end(ap);
  // The VFS answers its own ioctls for every file: those go to the memfd.
  if (!imulab::preload::is_vfs_ioctl(request)) {
    if (auto rc = serve_fd(fd, [&](auto& f) { return f.ioctl(request, reinterpret_cast<uintptr_t>(arg)); }))
      return static_cast<int>(*rc);
  }
  IMULAB_REAL(ioctl);
  return real_ioctl(fd, request, arg);
}

ssize_t read(int fd, void* buf, size_t count) {
  if (auto rc = serve_fd(fd, [&](auto& f) { return f.read(buf, count); })) return *rc;
  IMULAB_REAL(read);
  return real_read(fd, buf, count);
}

ssize_t write(int fd, const void* buf, size_t count) {
  if (auto rc = serve_fd(fd, [&](auto& f) { return f.write(buf, count); })) return *rc;
  IMULAB_REAL(write);
  return real_write(fd, buf, count);
}

// ---------------------------------------------------------------- access, stat

// The node exists and the user may read and write it (as a member of group
// i2c on a Pi); nobody may execute it.
static int access_served(int mode) {
  if (mode & X_OK) {
    errno = EACCES;
    return -1;
  }
  return 0;
}

int access(const char* path, int mode) noexcept {
  if (is_served_path(AT_FDCWD, path)) return access_served(mode);
  IMULAB_REAL(access);
  return real_access(path, mode);
}

int faccessat(int dirfd, const char* path, int mode, int flags) noexcept {
  if (is_served_path(dirfd, path)) return access_served(mode);
  IMULAB_REAL(faccessat);
  return real_faccessat(dirfd, path, mode, flags);
}

// std::filesystem (libstdc++) calls stat(), lstat() and fstat64(); the
// fstatat pair covers programs that use the *at() forms, statx() the
// coreutils (ls -l, stat), the __xstat family below older binaries. On
// x86-64 and aarch64 struct stat64 is struct stat.
static_assert(sizeof(struct stat) == sizeof(struct stat64));

int stat(const char* path, struct stat* st) noexcept {
  if (imulab::preload::stat_served_path(AT_FDCWD, path, st)) return 0;
  IMULAB_REAL(stat);
  return real_stat(path, st);
}

int stat64(const char* path, struct stat64* st) noexcept {
  if (imulab::preload::stat_served_path(AT_FDCWD, path, reinterpret_cast<struct stat*>(st))) return 0;
  IMULAB_REAL(stat64);
  return real_stat64(path, st);
}

int lstat(const char* path, struct stat* st) noexcept {
  if (imulab::preload::stat_served_path(AT_FDCWD, path, st)) return 0;
  IMULAB_REAL(lstat);
  return real_lstat(path, st);
}

int lstat64(const char* path, struct stat64* st) noexcept {
  if (imulab::preload::stat_served_path(AT_FDCWD, path, reinterpret_cast<struct stat*>(st))) return 0;
  IMULAB_REAL(lstat64);
  return real_lstat64(path, st);
}

int fstat(int fd, struct stat* st) noexcept {
  IMULAB_REAL(fstat);
  const bool served = is_served_fd(fd);
  const int rc = real_fstat(fd, st);
  if (rc == 0 && served) imulab::preload::make_device_stat(st);
  return rc;
}

int fstat64(int fd, struct stat64* st) noexcept {
  IMULAB_REAL(fstat64);
  const bool served = is_served_fd(fd);
  const int rc = real_fstat64(fd, st);
  if (rc == 0 && served) imulab::preload::make_device_stat(reinterpret_cast<struct stat*>(st));
  return rc;
}

// The pre-2.33 glibc entry points behind stat() and fstat(): binaries built
// against an older glibc call them, and so does ThreadSanitizer's fstat()
// interceptor (GCC 12), which forwards to __fxstat. `ver` is glibc's
// _STAT_VER, passed on; on x86-64 and aarch64 the layout is struct stat.
using XstatFn = int (*)(int, const char*, struct stat*);
using FxstatFn = int (*)(int, int, struct stat*);

static int xstat_via(XstatFn real, int ver, const char* path, struct stat* st) {
  if (imulab::preload::stat_served_path(AT_FDCWD, path, st)) return 0;
  if (real == nullptr) {
    errno = ENOSYS;
    return -1;
  }
  return real(ver, path, st);
}

static int fxstat_via(FxstatFn real, int ver, int fd, struct stat* st) {
  if (real == nullptr) {
    errno = ENOSYS;
    return -1;
  }
  const bool served = is_served_fd(fd);
  const int rc = real(ver, fd, st);
  if (rc == 0 && served) imulab::preload::make_device_stat(st);
  return rc;
}

int __xstat(int ver, const char* path, struct stat* st) noexcept {
  static const auto real = imulab::preload::next_symbol<XstatFn>("__xstat");
  return xstat_via(real, ver, path, st);
}
int __xstat64(int ver, const char* path, struct stat* st) noexcept {
  static const auto real = imulab::preload::next_symbol<XstatFn>("__xstat64");
  return xstat_via(real, ver, path, st);
}
int __lxstat(int ver, const char* path, struct stat* st) noexcept {
  static const auto real = imulab::preload::next_symbol<XstatFn>("__lxstat");
  return xstat_via(real, ver, path, st);
}
int __lxstat64(int ver, const char* path, struct stat* st) noexcept {
  static const auto real = imulab::preload::next_symbol<XstatFn>("__lxstat64");
  return xstat_via(real, ver, path, st);
}
int __fxstat(int ver, int fd, struct stat* st) noexcept {
  static const auto real = imulab::preload::next_symbol<FxstatFn>("__fxstat");
  return fxstat_via(real, ver, fd, st);
}
int __fxstat64(int ver, int fd, struct stat* st) noexcept {
  static const auto real = imulab::preload::next_symbol<FxstatFn>("__fxstat64");
  return fxstat_via(real, ver, fd, st);
}

// fstatat(fd, "", st, AT_EMPTY_PATH) is fstat(fd).
static bool is_empty_path_of_served_fd(int dirfd, const char* path, int flags) {
  if (!(flags & AT_EMPTY_PATH) || path == nullptr || path[0] != '\0') return false;
  return is_served_fd(dirfd);
}

int fstatat(int dirfd, const char* path, struct stat* st, int flags) noexcept {
  if (imulab::preload::stat_served_path(dirfd, path, st)) return 0;
  IMULAB_REAL(fstatat);
  const bool served_fd = is_empty_path_of_served_fd(dirfd, path, flags);
  const int rc = real_fstatat(dirfd, path, st, flags);
  if (rc == 0 && served_fd) imulab::preload::make_device_stat(st);
  return rc;
}

int fstatat64(int dirfd, const char* path, struct stat64* st, int flags) noexcept {
  if (imulab::preload::stat_served_path(dirfd, path, reinterpret_cast<struct stat*>(st))) return 0;
  IMULAB_REAL(fstatat64);
  const bool served_fd = is_empty_path_of_served_fd(dirfd, path, flags);
  const int rc = real_fstatat64(dirfd, path, st, flags);
  if (rc == 0 && served_fd) imulab::preload::make_device_stat(reinterpret_cast<struct stat*>(st));
  return rc;
}

int statx(int dirfd, const char* path, int flags, unsigned int mask, struct statx* stx) noexcept {
  if (imulab::preload::is_served_path(dirfd, path)) {
    imulab::preload::fill_device_statx(stx);
    return 0;
  }
  IMULAB_REAL(statx);
  const bool served_fd = is_empty_path_of_served_fd(dirfd, path, flags);
  const int rc = real_statx(dirfd, path, flags, mask, stx);
  if (rc == 0 && served_fd) {
    stx->stx_mode = static_cast<uint16_t>(S_IFCHR | 0660);
    stx->stx_rdev_major = imulab::preload::kI2cDevMajor;
    stx->stx_rdev_minor = imulab::preload::kBusNumber;
    stx->stx_size = 0;
    stx->stx_blocks = 0;
  }
  return rc;
}

// ls -l asks for the SELinux label (lgetxattr "security.selinux"): the node
// has no extended attributes, as on Raspberry Pi OS's devtmpfs without
// SELinux.
ssize_t getxattr(const char* path, const char* name, void* value, size_t size) noexcept {
  if (is_served_path(AT_FDCWD, path)) {
    errno = ENODATA;
    return -1;
  }
  IMULAB_REAL(getxattr);
  return real_getxattr(path, name, value, size);
}

ssize_t lgetxattr(const char* path, const char* name, void* value, size_t size) noexcept {
  if (is_served_path(AT_FDCWD, path)) {
    errno = ENODATA;
    return -1;
  }
  IMULAB_REAL(lgetxattr);
  return real_lgetxattr(path, name, value, size);
}

ssize_t listxattr(const char* path, char* list, size_t size) noexcept {
  if (is_served_path(AT_FDCWD, path)) return 0;
  IMULAB_REAL(listxattr);
  return real_listxattr(path, list, size);
}

ssize_t llistxattr(const char* path, char* list, size_t size) noexcept {
  if (is_served_path(AT_FDCWD, path)) return 0;
  IMULAB_REAL(llistxattr);
  return real_llistxattr(path, list, size);
}

}  // extern "C"
#pragma GCC visibility pop
