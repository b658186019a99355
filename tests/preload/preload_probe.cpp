// Runs UNDER LD_PRELOAD=libimulab_preload.so, started by test_preload
// (PreloadLinuxBackend.ProbeUnderThePreloadPasses); not a ctest test of its
// own. What a program linked with imulab's Linux backend sees on
// /dev/i2c-1, compared with the same reads done in-process on an
// EmulatedStick's bus (this program's own copy of the emulator; the
// preload's copy is hidden inside the .so).
#include <dlfcn.h>
#include <fcntl.h>
#include <linux/i2c-dev.h>
#include <linux/i2c.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "bus/linux_i2c_dev.hpp"
#include "preload/emulated_i2c_dev.hpp"
#include "sim/stick.hpp"

extern "C" int __open_2(const char* path, int flags);

namespace imulab::preload {
namespace {

bool under_preload() {
  const char* p = std::getenv("LD_PRELOAD");
  return p != nullptr && std::strstr(p, "libimulab_preload.so") != nullptr &&
         std::getenv("IMULAB_PRELOAD_PROBE_CHILD") != nullptr;
}

class Probe : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(under_preload()) << "run through test_preload, which sets LD_PRELOAD and IMULAB_PRELOAD_PROBE_CHILD";
  }
};

// One register read as drivers do it: write the pointer, repeated START,
// read `n` bytes, one transfer.
Result<std::vector<uint8_t>> read_registers(bus::I2cBus& bus, uint16_t address, uint8_t reg, size_t n) {
  std::vector<uint8_t> out(n);
  bus::I2cMessage msgs[2] = {bus::I2cMessage::write(address, {&reg, 1}), bus::I2cMessage::read(address, out)};
  IMULAB_TRY(bus.transfer(msgs));
  return out;
}

struct RegisterBlock {
  uint16_t address;
  uint8_t reg;
  size_t length;
  const char* what;
};

// Identification and configuration registers: fixed at power-on, so the
// preload's stick (real time) and the in-process one (virtual time) agree.
const RegisterBlock kBlocks[] = {
    {0x53, 0x00, 1, "ADXL345 DEVID"},
    {0x53, 0x2C, 2, "ADXL345 BW_RATE, POWER_CTL"},
    {0x53, 0x31, 1, "ADXL345 DATA_FORMAT"},
    {0x53, 0x38, 1, "ADXL345 FIFO_CTL"},
    // Not the Mode register: it leaves single mode by itself once the
    // power-on measurement is done (6 ms), so its value depends on time.
    {0x1E, 0x00, 2, "HMC5883L Configuration A, B"},
    {0x1E, 0x0A, 3, "HMC5883L Identification A, B, C"},
    {0x68, 0x00, 1, "ITG-3200 WHO_AM_I"},
    {0x68, 0x15, 2, "ITG-3200 SMPLRT_DIV, DLPF_FS"},
    {0x68, 0x17, 1, "ITG-3200 INT_CFG"},
    {0x68, 0x3E, 1, "ITG-3200 PWR_MGM"},
};

TEST_F(Probe, LinuxBackendReadsWhatTheStickHoldsInProcess) {
  auto dev = bus::LinuxI2cDev::open("/dev/i2c-1");
  ASSERT_TRUE(dev.ok()) << dev.error().to_string();
  EXPECT_EQ((*dev)->functionality(), kBcm2835Functionality);

  // Both sticks power on at their creation (the preload's on CLOCK_MONOTONIC
  // from its first open, this one in virtual time).
  VirtualClock clock;
  sim::EmulatedStick stick(sim::StickConfig{}, clock);
  for (const RegisterBlock& b : kBlocks) {
    auto via_preload = read_registers(**dev, b.address, b.reg, b.length);
    auto in_process = read_registers(stick.bus(), b.address, b.reg, b.length);
    ASSERT_TRUE(via_preload.ok()) << b.what << ": " << via_preload.error().to_string();
    ASSERT_TRUE(in_process.ok()) << b.what << ": " << in_process.error().to_string();
    EXPECT_EQ(*via_preload, *in_process) << b.what;
  }
  // Datasheet identification values.
  EXPECT_EQ(read_registers(**dev, 0x53, 0x00, 1).value(), std::vector<uint8_t>{0xE5});
  EXPECT_EQ(read_registers(**dev, 0x1E, 0x0A, 3).value(), (std::vector<uint8_t>{'H', '4', '3'}));
  EXPECT_EQ(read_registers(**dev, 0x68, 0x00, 1).value().at(0) & 0x7E, 0x68);  // bits 6:1 = 110100
}

TEST_F(Probe, AbsentAddressIsANackWithRemoteIo) {
  auto dev = bus::LinuxI2cDev::open("/dev/i2c-1");
  ASSERT_TRUE(dev.ok()) << dev.error().to_string();
  auto r = read_registers(**dev, 0x42, 0x00, 1);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().kind, ErrorKind::Nack);
  EXPECT_EQ(r.error().errno_value, EREMOTEIO);
  EXPECT_EQ(r.error().device, "/dev/i2c-1");
}

TEST_F(Probe, TheNodeLooksLikeAnI2cCharacterDevice) {
  EXPECT_TRUE(bus::i2c_device_exists("/dev/i2c-1"));  // access(F_OK)
  EXPECT_TRUE(std::filesystem::exists("/dev/i2c-1"));  // stat
  EXPECT_TRUE(std::filesystem::is_character_file("/dev/i2c-1"));
  EXPECT_TRUE(std::filesystem::is_character_file(std::filesystem::symlink_status("/dev/i2c-1")));  // lstat
  EXPECT_FALSE(std::filesystem::exists("/dev/i2c/1"));  // a Pi has no /dev/i2c/ directory
  EXPECT_FALSE(std::filesystem::exists("/dev/i2c-2"));
  EXPECT_FALSE(bus::i2c_device_exists("/dev/i2c-0"));
  struct stat st {};
  ASSERT_EQ(::stat("/dev/i2c-1", &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode));
  EXPECT_EQ(major(st.st_rdev), 89u);  // i2c-dev's character major
  EXPECT_EQ(minor(st.st_rdev), 1u);
  EXPECT_EQ(::access("/dev/i2c-1", R_OK | W_OK), 0);
  EXPECT_EQ(::access("/dev/i2c-1", X_OK), -1);
  EXPECT_EQ(errno, EACCES);
  EXPECT_EQ(::faccessat(AT_FDCWD, "/dev/./i2c-1", R_OK, 0), 0);

  const int fd = ::open("/dev/i2c-1", O_RDWR | O_CLOEXEC);
  ASSERT_GE(fd, 0) << std::strerror(errno);
  struct stat fst {};
  ASSERT_EQ(::fstat(fd, &fst), 0);
  EXPECT_TRUE(S_ISCHR(fst.st_mode));
  EXPECT_EQ(fst.st_rdev, st.st_rdev);
  EXPECT_EQ(::fcntl(fd, F_GETFD) & FD_CLOEXEC, FD_CLOEXEC);  // O_CLOEXEC honoured
  ::close(fd);
}

// Binaries built against glibc before 2.33 call __xstat/__lxstat/__fxstat
// (and so does ThreadSanitizer's fstat); their first argument is _STAT_VER.
TEST_F(Probe, TheOldGlibcStatEntryPointsSeeTheDeviceToo) {
#if defined(__x86_64__)
  constexpr int kStatVer = 1;
#else
  constexpr int kStatVer = 0;
#endif
  using PathStat = int (*)(int, const char*, struct stat*);
  using FdStat = int (*)(int, int, struct stat*);
  const int fd = ::open("/dev/i2c-1", O_RDWR | O_CLOEXEC);
  ASSERT_GE(fd, 0) << std::strerror(errno);
  for (const char* name : {"__xstat", "__xstat64", "__lxstat", "__lxstat64"}) {
    const auto fn = reinterpret_cast<PathStat>(::dlsym(RTLD_DEFAULT, name));
    ASSERT_NE(fn, nullptr) << name;
    struct stat st {};
    ASSERT_EQ(fn(kStatVer, "/dev/i2c-1", &st), 0) << name << ": " << std::strerror(errno);
    EXPECT_TRUE(S_ISCHR(st.st_mode)) << name;
    EXPECT_EQ(major(st.st_rdev), 89u) << name;
  }
  for (const char* name : {"__fxstat", "__fxstat64"}) {
    const auto fn = reinterpret_cast<FdStat>(::dlsym(RTLD_DEFAULT, name));
    ASSERT_NE(fn, nullptr) << name;
    struct stat st {};
    ASSERT_EQ(fn(kStatVer, fd, &st), 0) << name << ": " << std::strerror(errno);
    EXPECT_TRUE(S_ISCHR(st.st_mode)) << name;
    EXPECT_EQ(minor(st.st_rdev), 1u) << name;
  }
  ::close(fd);
}

TEST_F(Probe, EveryOpenFlavourReachesTheEmulation) {
  unsigned long funcs = 0;
  auto check = [&](int fd, const char* how) {
    ASSERT_GE(fd, 0) << how << ": " << std::strerror(errno);
    funcs = 0;
    EXPECT_EQ(::ioctl(fd, I2C_FUNCS, &funcs), 0) << how;
    EXPECT_EQ(funcs, kBcm2835Functionality) << how;
    ::close(fd);
  };
  check(::open("/dev/i2c-1", O_RDWR), "open");
  check(::open64("/dev/i2c-1", O_RDWR), "open64");
  check(::openat(AT_FDCWD, "/dev/i2c-1", O_RDWR), "openat");
  check(__open_2("/dev/i2c-1", O_RDWR), "__open_2");
  const int dev_dir = ::open("/dev", O_RDONLY | O_DIRECTORY);
  ASSERT_GE(dev_dir, 0);
  check(::openat(dev_dir, "i2c-1", O_RDWR), "openat relative to /dev");
  ::close(dev_dir);
  const std::string cwd = std::filesystem::current_path();
  ASSERT_EQ(::chdir("/dev"), 0);
  check(::open("./i2c-1", O_RDWR), "relative to the working directory");
  ASSERT_EQ(::chdir(cwd.c_str()), 0);
  EXPECT_EQ(::open("/dev/i2c-1", O_RDWR | O_DIRECTORY), -1);
  EXPECT_EQ(errno, ENOTDIR);
}

TEST_F(Probe, RawIoctlErrorsMatchTheKernel) {
  const int fd = ::open("/dev/i2c-1", O_RDWR);
  ASSERT_GE(fd, 0) << std::strerror(errno);
  // SMBus read byte data from an address nobody answers.
  ASSERT_EQ(::ioctl(fd, I2C_SLAVE, 0x42), 0);
  i2c_smbus_data data{};
  i2c_smbus_ioctl_data smbus{I2C_SMBUS_READ, 0x00, I2C_SMBUS_BYTE_DATA, &data};
  EXPECT_EQ(::ioctl(fd, I2C_SMBUS, &smbus), -1);
  EXPECT_EQ(errno, EREMOTEIO);
  // SMBus block read: the Pi's adapter cannot.
  ASSERT_EQ(::ioctl(fd, I2C_SLAVE, 0x53), 0);
  i2c_smbus_ioctl_data block{I2C_SMBUS_READ, 0x00, I2C_SMBUS_BLOCK_DATA, &data};
  EXPECT_EQ(::ioctl(fd, I2C_SMBUS, &block), -1);
  EXPECT_EQ(errno, EOPNOTSUPP);
  // 43 messages: one more than I2C_RDWR_IOCTL_MAX_MSGS.
  uint8_t reg = 0;
  std::vector<i2c_msg> msgs(I2C_RDWR_IOCTL_MAX_MSGS + 1, i2c_msg{0x53, 0, 1, &reg});
  i2c_rdwr_ioctl_data rdwr{msgs.data(), static_cast<__u32>(msgs.size())};
  EXPECT_EQ(::ioctl(fd, I2C_RDWR, &rdwr), -1);
  EXPECT_EQ(errno, EINVAL);
  rdwr.nmsgs = I2C_RDWR_IOCTL_MAX_MSGS;
  EXPECT_EQ(::ioctl(fd, I2C_RDWR, &rdwr), I2C_RDWR_IOCTL_MAX_MSGS);
  // Addresses and modes.
  EXPECT_EQ(::ioctl(fd, I2C_SLAVE, 0x80), -1);
  EXPECT_EQ(errno, EINVAL);
  EXPECT_EQ(::ioctl(fd, I2C_TENBIT, 1), -1);
  EXPECT_EQ(errno, EINVAL);
  EXPECT_EQ(::ioctl(fd, I2C_PEC, 1), 0);
  EXPECT_EQ(::ioctl(fd, 0x5401 /* TCGETS */, &data), -1);
  EXPECT_EQ(errno, ENOTTY);
  ::close(fd);
}

TEST_F(Probe, ReadAndWriteAreI2cMessagesToTheSlaveAddress) {
  const int fd = ::open("/dev/i2c-1", O_RDWR);
  ASSERT_GE(fd, 0) << std::strerror(errno);
  ASSERT_EQ(::ioctl(fd, I2C_SLAVE, 0x1E), 0);
  const uint8_t reg = 0x0A;
  ASSERT_EQ(::write(fd, &reg, 1), 1) << std::strerror(errno);
  uint8_t id[3] = {};
  ASSERT_EQ(::read(fd, id, 3), 3) << std::strerror(errno);
  EXPECT_EQ(std::string(reinterpret_cast<char*>(id), 3), "H43");
  ASSERT_EQ(::ioctl(fd, I2C_SLAVE_FORCE, 0x42), 0);
  EXPECT_EQ(::read(fd, id, 1), -1);
  EXPECT_EQ(errno, EREMOTEIO);
  ::close(fd);
}

TEST_F(Probe, UnrelatedDescriptorsPassThroughUntouched) {
  int p[2];
  ASSERT_EQ(::pipe(p), 0);
  const int i2c = ::open("/dev/i2c-1", O_RDWR);  // something is served meanwhile
  ASSERT_GE(i2c, 0);
  ASSERT_EQ(::write(p[1], "abc", 3), 3);
  int pending = 0;
  EXPECT_EQ(::ioctl(p[0], FIONREAD, &pending), 0);  // the kernel answers
  EXPECT_EQ(pending, 3);
  unsigned long funcs = 0;
  EXPECT_EQ(::ioctl(p[0], I2C_FUNCS, &funcs), -1);  // a pipe is no i2c-dev node
  EXPECT_EQ(errno, ENOTTY);
  char buf[3];
  EXPECT_EQ(::read(p[0], buf, 3), 3);
  EXPECT_EQ(std::string(buf, 3), "abc");
  const int null_fd = ::open("/dev/null", O_RDWR);
  ASSERT_GE(null_fd, 0);
  EXPECT_EQ(::ioctl(null_fd, I2C_SLAVE, 0x53), -1);
  EXPECT_EQ(errno, ENOTTY);
  struct stat st {};
  ASSERT_EQ(::fstat(null_fd, &st), 0);
  EXPECT_EQ(major(st.st_rdev), 1u);  // /dev/null's own numbers, not i2c-dev's
  for (int fd : {p[0], p[1], i2c, null_fd}) ::close(fd);
}

TEST_F(Probe, ClosedAndDuplicatedDescriptors) {
  const int fd = ::open("/dev/i2c-1", O_RDWR);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::ioctl(fd, I2C_SLAVE, 0x53), 0);
  const int copy = ::dup(fd);
  ASSERT_GE(copy, 0);
  ::close(fd);
  // The duplicate shares the open file, slave address included.
  i2c_smbus_data data{};
  i2c_smbus_ioctl_data smbus{I2C_SMBUS_READ, 0x00, I2C_SMBUS_BYTE_DATA, &data};
  ASSERT_EQ(::ioctl(copy, I2C_SMBUS, &smbus), 0) << std::strerror(errno);
  EXPECT_EQ(data.byte, 0xE5);
  ::close(copy);
  unsigned long funcs = 0;
  EXPECT_EQ(::ioctl(copy, I2C_FUNCS, &funcs), -1);  // closed: the kernel's EBADF
  EXPECT_EQ(errno, EBADF);
}

TEST_F(Probe, ConcurrentUsersFromSeveralThreads) {
  std::atomic<int> failures{0};
  std::vector<std::thread> threads;
  for (uint16_t address : {0x53, 0x1E, 0x68, 0x53}) {
    threads.emplace_back([address, &failures] {
      const int fd = ::open("/dev/i2c-1", O_RDWR);
      if (fd < 0 || ::ioctl(fd, I2C_SLAVE, address) != 0) {
        ++failures;
        return;
      }
      const uint8_t reg = address == 0x1E ? 0x0A : 0x00;
      const uint8_t expected = address == 0x53 ? 0xE5 : address == 0x1E ? 'H' : 0x68;
      for (int i = 0; i < 200; ++i) {
        i2c_smbus_data data{};
        i2c_smbus_ioctl_data smbus{I2C_SMBUS_READ, reg, I2C_SMBUS_BYTE_DATA, &data};
        if (::ioctl(fd, I2C_SMBUS, &smbus) != 0 || (data.byte & (address == 0x68 ? 0x7E : 0xFF)) != expected)
          ++failures;
      }
      ::close(fd);
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(failures.load(), 0);
}

}  // namespace
}  // namespace imulab::preload
