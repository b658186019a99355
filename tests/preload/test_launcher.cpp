// The launcher behind `imulab emulate`: where it finds the preload library
// and how it runs a command with it.
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "child_process.hpp"

namespace imulab::preload {
namespace {

namespace fs = std::filesystem;
using testing::ChildResult;
using testing::run_child;

const std::string kLibrary = IMULAB_PRELOAD_LIB_PATH;
const std::string kHelper = IMULAB_LAUNCHER_HELPER_PATH;

// A scratch directory removed at the end of the test.
struct TempDir {
  TempDir() {
    std::string t = (fs::temp_directory_path() / "imulab-launcher-XXXXXX").string();
    path = mkdtemp(t.data());
  }
  ~TempDir() { fs::remove_all(path); }
  fs::path path;
};

std::string first_line(const std::string& s) { return s.substr(0, s.find('\n')); }

TEST(Launcher, FindsTheBuildTreeLibraryWhenNothingElseIsThere) {
  const ChildResult r = run_child({kHelper, "find"}, {{"IMULAB_PRELOAD_LIB", ""}});
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  EXPECT_EQ(fs::canonical(first_line(r.out)), fs::canonical(kLibrary));
}

TEST(Launcher, EnvironmentVariableComesFirst) {
  TempDir dir;
  const fs::path copy = dir.path / "libimulab_preload.so";
  fs::copy_file(kLibrary, copy);
  const ChildResult r = run_child({kHelper, "find"}, {{"IMULAB_PRELOAD_LIB", copy.string()}});
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  EXPECT_EQ(first_line(r.out), copy.string());
}

TEST(Launcher, EnvironmentVariableNamingNoFileIsAnError) {
  const ChildResult r = run_child({kHelper, "find"}, {{"IMULAB_PRELOAD_LIB", "/nonexistent/libimulab_preload.so"}});
  EXPECT_EQ(r.exit_code, 1) << r.describe();
  EXPECT_NE(r.err.find("/nonexistent/libimulab_preload.so"), std::string::npos) << r.err;
}

TEST(Launcher, FindsTheInstalledLayoutBesideTheProgram) {
  // <prefix>/bin/program and <prefix>/lib/imulab/libimulab_preload.so.
  TempDir prefix;
  fs::create_directories(prefix.path / "bin");
  fs::create_directories(prefix.path / "lib" / "imulab");
  fs::copy_file(kHelper, prefix.path / "bin" / "helper");
  fs::copy_file(kLibrary, prefix.path / "lib" / "imulab" / "libimulab_preload.so");
  const ChildResult r = run_child({(prefix.path / "bin" / "helper").string(), "find"}, {{"IMULAB_PRELOAD_LIB", ""}});
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  EXPECT_EQ(fs::canonical(first_line(r.out)), fs::canonical(prefix.path / "lib" / "imulab" / "libimulab_preload.so"));
}

TEST(Launcher, RunSetsThePreloadFirstAndTheConfig) {
  const ChildResult r = run_child(
      {kHelper, "run", "seed = 7", "--", "/bin/sh", "-c", "printf '%s|%s' \"$LD_PRELOAD\" \"$IMULAB_EMULATE_CONFIG\""},
      {{"IMULAB_PRELOAD_LIB", ""}, {"LD_PRELOAD", "libalready-there.so"}});
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  const std::string runtime = IMULAB_SANITIZER_RUNTIME;  // a sanitized build's runtime comes first
  EXPECT_EQ(r.out, (runtime.empty() ? "" : runtime + ":") + fs::canonical(kLibrary).string() +
                       ":libalready-there.so|seed = 7");
}

TEST(Launcher, RunGivesTheCommandTheEmulatedStick) {
  const std::string i2cget = "/usr/sbin/i2cget";
  ASSERT_EQ(::access(i2cget.c_str(), X_OK), 0) << "needs Debian's i2c-tools: `apt-get install i2c-tools`";
  const ChildResult r = run_child({kHelper, "run", "magnetometer = \"qmc5883l\"", "--", i2cget, "-y", "1", "0x53", "0x00"},
                                  {{"IMULAB_PRELOAD_LIB", ""}});
  ASSERT_EQ(r.exit_code, 0) << r.describe();
  EXPECT_EQ(r.out, "0xe5\n");
}

TEST(Launcher, CommandNotFoundIs127WithTheCommandAndErrno) {
  const ChildResult r = run_child({kHelper, "run", "", "--", "imulab-no-such-command"}, {{"IMULAB_PRELOAD_LIB", ""}});
  EXPECT_EQ(r.exit_code, 127) << r.describe();
  EXPECT_NE(r.err.find("imulab-no-such-command"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("No such file or directory"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("errno 2"), std::string::npos) << r.err;
}

TEST(Launcher, CommandNotExecutableIs126) {
  TempDir dir;
  const fs::path file = dir.path / "not-executable";
  std::ofstream(file) << "data\n";
  fs::permissions(file, fs::perms::owner_read | fs::perms::owner_write);
  const ChildResult r = run_child({kHelper, "run", "", "--", file.string()}, {{"IMULAB_PRELOAD_LIB", ""}});
  // As root, execve() still refuses a file without any execute bit.
  EXPECT_EQ(r.exit_code, 126) << r.describe();
  EXPECT_NE(r.err.find("Permission denied"), std::string::npos) << r.err;
}

TEST(Launcher, EmptyCommandIs127) {
  const ChildResult r = run_child({kHelper, "run", "", "--"}, {{"IMULAB_PRELOAD_LIB", ""}});
  EXPECT_EQ(r.exit_code, 127) << r.describe();
  EXPECT_NE(r.err.find("no command"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace imulab::preload
