// Unmodified Debian i2c-tools (4.3) under LD_PRELOAD=libimulab_preload.so
// see the emulated sensor stick on /dev/i2c-1 as they would see the real
// one on a Raspberry Pi; and imulab's own Linux backend does too (the probe
// program, run under the preload).
//
// Expected values are datasheet truth: ADXL345 DEVID (register 0x00) =
// 0xE5 (ADXL345 datasheet Rev. G, Table 19 and "Register 0x00—DEVID");
// HMC5883L Identification Registers A/B/C (0x0A-0x0C) = 'H' '4' '3' =
// 0x48 0x34 0x33 (HMC5883L datasheet, Table 2 and "Identification
// Register A/B/C"); ITG-3200 WHO_AM_I (0x00) = 0x68 with AD0 low (ITG-3200
// Product Specification Rev 1.4, section 8.1); the stick's addresses 0x53,
// 0x1E, 0x68 (SparkFun SEN-10724 schematic: ALT ADDRESS and AD0 tied low);
// the QMC5883L clone at 0x0D (QMC5883L datasheet 9.1).
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "child_process.hpp"

namespace imulab::preload {
namespace {

using testing::ChildResult;
using testing::run_child;

const std::string kLibrary = IMULAB_PRELOAD_LIB_PATH;
const std::string kProbe = IMULAB_PRELOAD_PROBE_PATH;

// The i2c-tools program `name`, or "" (the test then fails, naming the fix).
std::string tool(const std::string& name) {
  for (const char* dir : {"/usr/sbin/", "/sbin/", "/usr/bin/", "/bin/"}) {
    const std::string path = dir + name;
    if (::access(path.c_str(), X_OK) == 0) return path;
  }
  return "";
}

#define REQUIRE_TOOL(var, name)                                                                   \
  const std::string var = tool(name);                                                             \
  ASSERT_FALSE(var.empty()) << name << " not found in /usr/sbin: the end-to-end tests need Debian's " \
                            << "i2c-tools; install them with `apt-get install i2c-tools`"

ChildResult run_emulated(const std::vector<std::string>& argv, const std::string& config = "",
                         std::map<std::string, std::string> env = {}) {
  const std::string runtime = IMULAB_SANITIZER_RUNTIME;  // a sanitized build's, first (launcher.cpp)
  env["LD_PRELOAD"] = runtime.empty() ? kLibrary : runtime + ":" + kLibrary;
  env["IMULAB_EMULATE_CONFIG"] = config;
  return run_child(argv, env);
}

// i2cdetect's table: address -> cell ("--", "1e", "UU") for every address
// it printed a cell for (blank cells are addresses it did not probe).
std::map<int, std::string> parse_detect_table(const std::string& out) {
  std::map<int, std::string> cells;
  std::istringstream in(out);
  std::string line;
  while (std::getline(in, line)) {
    if (line.size() < 4 || line[2] != ':' || !std::isxdigit(static_cast<unsigned char>(line[0])) ||
        !std::isxdigit(static_cast<unsigned char>(line[1])))
      continue;
    const int row = std::stoi(line.substr(0, 2), nullptr, 16);
    for (int col = 0; col < 16; ++col) {
      const size_t at = 4 + static_cast<size_t>(col) * 3;
      if (at + 2 > line.size()) break;
      const std::string cell = line.substr(at, 2);
      if (cell != "  ") cells[row + col] = cell;
    }
  }
  return cells;
}

// i2cdetect -y 1 must show exactly `present` (as their hex numbers) and
// "--" at every other address it scans (0x08-0x77, its default range).
void expect_detect_shows(const ChildResult& r, const std::set<int>& present) {
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  const auto cells = parse_detect_table(r.out);
  ASSERT_EQ(cells.size(), 0x78u - 0x08u) << r.out;
  for (int a = 0x08; a <= 0x77; ++a) {
    ASSERT_TRUE(cells.count(a)) << "address " << a << " missing\n" << r.out;
    char hex[3];
    std::snprintf(hex, sizeof hex, "%02x", a);
    EXPECT_EQ(cells.at(a), present.count(a) ? std::string(hex) : "--") << "address 0x" << hex << "\n" << r.out;
  }
}

TEST(PreloadI2cTools, DetectShowsTheThreeChipsOfTheStick) {
  REQUIRE_TOOL(i2cdetect, "i2cdetect");
  expect_detect_shows(run_emulated({i2cdetect, "-y", "1"}), {0x1E, 0x53, 0x68});
}

TEST(PreloadI2cTools, DetectShowsTheCloneMagnetometerAt0x0D) {
  REQUIRE_TOOL(i2cdetect, "i2cdetect");
  expect_detect_shows(run_emulated({i2cdetect, "-y", "1"}, "magnetometer = \"qmc5883l\"\n"), {0x0D, 0x53, 0x68});
}

TEST(PreloadI2cTools, DetectWithoutGyroscopeHasNo0x68) {
  REQUIRE_TOOL(i2cdetect, "i2cdetect");
  expect_detect_shows(run_emulated({i2cdetect, "-y", "1"}, "gyroscope = false\n"), {0x1E, 0x53});
}

TEST(PreloadI2cTools, DetectFollowsTheAlternativeAddressPins) {
  REQUIRE_TOOL(i2cdetect, "i2cdetect");
  expect_detect_shows(run_emulated({i2cdetect, "-y", "1"}, "accel_address = 0x1D\ngyro_address = 0x69\n"),
                      {0x1D, 0x1E, 0x69});
}

TEST(PreloadI2cTools, DetectQuickWriteModeAgrees) {
  REQUIRE_TOOL(i2cdetect, "i2cdetect");
  // -q: SMBus quick write at every address (the default mode uses receive
  // byte at 0x30-0x37 and 0x50-0x5F instead).
  expect_detect_shows(run_emulated({i2cdetect, "-y", "-q", "1"}), {0x1E, 0x53, 0x68});
}

TEST(PreloadI2cTools, FunctionalityIsTheRaspberryPisAdapter) {
  REQUIRE_TOOL(i2cdetect, "i2cdetect");
  const ChildResult r = run_emulated({i2cdetect, "-F", "1"});
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  // "SMBus Block Read                 no": name, spaces, yes or no.
  std::map<std::string, std::string> f;
  std::istringstream in(r.out);
  std::string line;
  while (std::getline(in, line)) {
    const size_t sep = line.find_last_of(' ');
    if (sep == std::string::npos) continue;
    const std::string value = line.substr(sep + 1);
    if (value != "yes" && value != "no") continue;
    std::string name = line.substr(0, sep);
    name.erase(name.find_last_not_of(' ') + 1);
    f[name] = value;
  }
  // i2c-bcm2835: I2C_FUNC_I2C | I2C_FUNC_SMBUS_EMUL.
  const std::map<std::string, std::string> expected{
      {"I2C", "yes"},
      {"SMBus Quick Command", "yes"},
      {"SMBus Send Byte", "yes"},
      {"SMBus Receive Byte", "yes"},
      {"SMBus Write Byte", "yes"},
      {"SMBus Read Byte", "yes"},
      {"SMBus Write Word", "yes"},
      {"SMBus Read Word", "yes"},
      {"SMBus Process Call", "yes"},
      {"SMBus Block Write", "yes"},
      {"SMBus Block Read", "no"},
      {"SMBus Block Process Call", "no"},
      {"SMBus PEC", "yes"},
      {"I2C Block Write", "yes"},
      {"I2C Block Read", "yes"},
  };
  EXPECT_EQ(f, expected) << r.out;  // i2c-tools 4.3 prints exactly these lines
}

TEST(PreloadI2cTools, GetReadsTheAccelerometerId) {
  REQUIRE_TOOL(i2cget, "i2cget");
  const ChildResult r = run_emulated({i2cget, "-y", "1", "0x53", "0x00"});
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  EXPECT_EQ(r.out, "0xe5\n");
}

TEST(PreloadI2cTools, GetReadsTheGyroscopeId) {
  REQUIRE_TOOL(i2cget, "i2cget");
  const ChildResult r = run_emulated({i2cget, "-y", "1", "0x68", "0x00"});
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  EXPECT_EQ(r.out, "0x68\n");
}

TEST(PreloadI2cTools, GetWordIsLittleEndian) {
  REQUIRE_TOOL(i2cget, "i2cget");
  // Word at 0x0A: low byte register 0x0A 'H', high byte 0x0B '4'.
  const ChildResult r = run_emulated({i2cget, "-y", "1", "0x1e", "0x0a", "w"});
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  EXPECT_EQ(r.out, "0x3448\n");
}

TEST(PreloadI2cTools, GetI2cBlockReadsTheMagnetometerId) {
  REQUIRE_TOOL(i2cget, "i2cget");
  // i2cget 4.3 mode 'i' with a length: one I2C block read.
  const ChildResult r = run_emulated({i2cget, "-y", "1", "0x1e", "0x0a", "i", "3"});
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  EXPECT_EQ(r.out, "0x48 0x34 0x33\n");
}

TEST(PreloadI2cTools, GetSmbusBlockReadIsRefusedAsOnThePi) {
  REQUIRE_TOOL(i2cget, "i2cget");
  // Mode 's' needs I2C_FUNC_SMBUS_READ_BLOCK_DATA, which I2C_FUNCS lacks.
  const ChildResult r = run_emulated({i2cget, "-y", "1", "0x53", "0x00", "s"});
  EXPECT_NE(r.exit_code, 0) << r.describe();
  EXPECT_EQ(r.out, "");
  EXPECT_NE(r.err.find("SMBus block read"), std::string::npos) << r.describe();
}

TEST(PreloadI2cTools, GetFromAnAbsentAddressFails) {
  REQUIRE_TOOL(i2cget, "i2cget");
  const ChildResult r = run_emulated({i2cget, "-y", "1", "0x42", "0x00"});
  EXPECT_NE(r.exit_code, 0) << r.describe();
  EXPECT_EQ(r.out, "");
  EXPECT_NE(r.err.find("Read failed"), std::string::npos) << r.describe();
}

TEST(PreloadI2cTools, DumpShowsTheHmc5883lIdentification) {
  REQUIRE_TOOL(i2cdump, "i2cdump");
  const ChildResult r = run_emulated({i2cdump, "-y", "1", "0x1e"});
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  // Row "00: " holds registers 0x00-0x0F as 16 hex cells.
  std::istringstream in(r.out);
  std::string line, row0;
  while (std::getline(in, line))
    if (line.rfind("00: ", 0) == 0) row0 = line;
  ASSERT_FALSE(row0.empty()) << r.out;
  EXPECT_EQ(row0.substr(4 + 0x0A * 3, 8), "48 34 33") << row0;
  // Identification is ASCII "H43" in the dump's text column too.
  EXPECT_NE(row0.find("H43"), std::string::npos) << row0;
}

TEST(PreloadI2cTools, SetWritesAndReadsBackInTheSameProcess) {
  REQUIRE_TOOL(i2cset, "i2cset");
  // POWER_CTL (0x2D) Measure bit (ADXL345 datasheet, Register 0x2D).
  const ChildResult r = run_emulated({i2cset, "-y", "-r", "1", "0x53", "0x2d", "0x08"});
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  EXPECT_NE(r.out.find("readback matched"), std::string::npos) << r.describe();
}

TEST(PreloadI2cTools, EachProcessHasItsOwnStick) {
  REQUIRE_TOOL(i2cset, "i2cset");
  REQUIRE_TOOL(i2cget, "i2cget");
  // One emulator per process: what i2cset wrote is gone for the next
  // program, which sees the power-on value of POWER_CTL (0x00).
  ASSERT_EQ(run_emulated({i2cset, "-y", "1", "0x53", "0x2d", "0x08"}).exit_code, 0);
  const ChildResult r = run_emulated({i2cget, "-y", "1", "0x53", "0x2d"});
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  EXPECT_EQ(r.out, "0x00\n");
}

TEST(PreloadI2cTools, InvalidConfigFailsTheOpenWithOneMessage) {
  REQUIRE_TOOL(i2cget, "i2cget");
  const ChildResult r = run_emulated({i2cget, "-y", "1", "0x53", "0x00"}, "no_such_key = 1\n");
  EXPECT_NE(r.exit_code, 0) << r.describe();
  // The error is printed once, by the one open of /dev/i2c-1.
  size_t count = 0;
  for (size_t at = r.err.find("imulab-emulate: "); at != std::string::npos; at = r.err.find("imulab-emulate: ", at + 1))
    ++count;
  EXPECT_EQ(count, 1u) << r.err;
  EXPECT_NE(r.err.find("no_such_key"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("Invalid argument"), std::string::npos) << r.err;  // open() failed with EINVAL
}

TEST(PreloadI2cTools, TraceFileGetsOneLinePerTransfer) {
  REQUIRE_TOOL(i2cget, "i2cget");
  char path[] = "/tmp/imulab-preload-trace-XXXXXX";
  const int fd = mkstemp(path);
  ASSERT_GE(fd, 0);
  close(fd);
  const ChildResult r = run_emulated({i2cget, "-y", "1", "0x53", "0x00"}, "", {{"IMULAB_EMULATE_TRACE", path}});
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  std::remove(path);
  EXPECT_EQ(text.str(), "0x53 W 00 | 0x53 R 1: e5 -> ok\n");
}

TEST(PreloadI2cTools, UnusableTraceFileFailsTheOpen) {
  REQUIRE_TOOL(i2cget, "i2cget");
  const ChildResult r = run_emulated({i2cget, "-y", "1", "0x53", "0x00"}, "",
                                     {{"IMULAB_EMULATE_TRACE", "/nonexistent-dir/trace.txt"}});
  EXPECT_NE(r.exit_code, 0) << r.describe();
  EXPECT_NE(r.err.find("imulab-emulate: cannot open IMULAB_EMULATE_TRACE file /nonexistent-dir/trace.txt"),
            std::string::npos)
      << r.err;
}

TEST(PreloadI2cTools, ProgramsThatNeverOpenTheBusNeverBuildTheStick) {
  // Even a broken configuration goes unnoticed by a program that does not
  // touch /dev/i2c-1: nothing is built at library load.
  const ChildResult r = run_emulated({"/bin/sh", "-c", "echo quiet"}, "not valid toml [[[");
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  EXPECT_EQ(r.out, "quiet\n");
  EXPECT_EQ(r.err, "");
}

TEST(PreloadI2cTools, OtherFilesAndProgramsAreUntouched) {
  // A shell under the preload: the node looks like a character device the
  // user can read and write; other paths behave as without the preload.
  const ChildResult r = run_emulated(
      {"/bin/sh", "-c",
       "test -c /dev/i2c-1 && test -r /dev/i2c-1 && test -w /dev/i2c-1 && ! test -x /dev/i2c-1 && "
       "! test -e /dev/i2c-2 && echo hello > /dev/null && printf 'ok\\n' && head -c 3 /proc/self/cmdline | wc -c"});
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  EXPECT_EQ(r.out, "ok\n3\n");
}

TEST(PreloadI2cTools, CoreutilsSeeTheCharacterDevice) {
  // stat(1) and ls(1) use statx(): major 89 (0x59), minor 1.
  const ChildResult r = run_emulated({"/usr/bin/stat", "-c", "%F %t:%T %a", "/dev/i2c-1"});
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  EXPECT_EQ(r.out, "character special file 59:1 660\n");
  const ChildResult ls = run_emulated({"/bin/ls", "-l", "/dev/i2c-1"});
  ASSERT_EQ(ls.exit_code, 0) << ls.describe();
  EXPECT_EQ(ls.out.rfind("crw-rw---- ", 0), 0u) << ls.out;
  EXPECT_NE(ls.out.find(" 89, 1 "), std::string::npos) << ls.out;
  EXPECT_EQ(ls.err, "");
}

TEST(PreloadLinuxBackend, ProbeUnderThePreloadPasses) {
  // The probe (preload_probe.cpp) is a gtest program run here as a child
  // with the preload: LinuxI2cDev, raw ioctls, stat/access, fd hygiene.
  const ChildResult r = run_emulated({kProbe}, "", {{"IMULAB_PRELOAD_PROBE_CHILD", "1"}});
  EXPECT_EQ(r.exit_code, 0) << r.describe();
  EXPECT_NE(r.out.find("[  PASSED  ]"), std::string::npos) << r.describe();
  EXPECT_EQ(r.out.find("[  FAILED  ]"), std::string::npos) << r.describe();
}

}  // namespace
}  // namespace imulab::preload
