// packaging/systemd: what can be checked without a Pi or a running systemd.
// - systemd-analyze verify accepts the configured unit;
// - the unit's Environment= defaults are the options file's, so the service
//   behaves the same with and without /etc/default/imulab-record;
// - the ExecStart line, with the options file's values substituted as
//   systemd does (systemd.service(5) "Command lines": ${X} is one word, $X
//   splits on whitespace), is a command line imulab record accepts: run on
//   the emulator until SIGTERM (what systemctl stop sends) it leaves one
//   complete part.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "record/reader.hpp"
#include "record/rotating_writer.hpp"
#include "run_command.hpp"
#include "scratch_dir.hpp"

using imulab::testing::imulab_binary;
using imulab::testing::run_command;
namespace fs = std::filesystem;

namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t");
  if (a == std::string::npos) return "";
  return s.substr(a, s.find_last_not_of(" \t") - a + 1);
}

// The values of KEY= lines in the [Service] section (comments skipped).
std::vector<std::string> service_values(const std::string& unit, const std::string& key) {
  std::vector<std::string> out;
  bool in_service = false;
  for (const auto& raw : lines_of(unit)) {
    const std::string line = trim(raw);
    if (line.empty() || line[0] == '#' || line[0] == ';') continue;
    if (line[0] == '[') {
      in_service = line == "[Service]";
      continue;
    }
    if (in_service && line.rfind(key + "=", 0) == 0) out.push_back(line.substr(key.size() + 1));
  }
  return out;
}

// Environment=A=b or Environment="A=b c" (one assignment per line here).
std::map<std::string, std::string> unit_environment(const std::string& unit) {
  std::map<std::string, std::string> env;
  for (std::string v : service_values(unit, "Environment")) {
    if (v.size() >= 2 && v.front() == '"' && v.back() == '"') v = v.substr(1, v.size() - 2);
    const auto eq = v.find('=');
    EXPECT_NE(eq, std::string::npos) << v;
    env[v.substr(0, eq)] = v.substr(eq + 1);
  }
  return env;
}

// An EnvironmentFile: KEY=VALUE lines, # comments (systemd.exec(5)); our
// values use no quotes or escapes, which this test insists on.
std::map<std::string, std::string> env_file(const std::string& path) {
  std::map<std::string, std::string> env;
  for (const auto& raw : lines_of(slurp(path))) {
    const std::string line = trim(raw);
    if (line.empty() || line[0] == '#') continue;
    const auto eq = line.find('=');
    EXPECT_NE(eq, std::string::npos) << line;
    const std::string value = line.substr(eq + 1);
    EXPECT_EQ(value.find_first_of("\"'\\$"), std::string::npos) << "keep the values literal: " << line;
    env[line.substr(0, eq)] = value;
  }
  return env;
}

std::vector<std::string> words(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

// ExecStart as systemd expands it: ${X} one argument, $X its words.
std::vector<std::string> expand_exec_start(const std::string& line, const std::map<std::string, std::string>& env) {
  std::vector<std::string> argv;
  for (const auto& w : words(line)) {
    if (w.size() > 3 && w.rfind("${", 0) == 0 && w.back() == '}') {
      const auto it = env.find(w.substr(2, w.size() - 3));
      EXPECT_NE(it, env.end()) << w;
      if (it != env.end()) argv.push_back(it->second);
    } else if (w.size() > 1 && w[0] == '$') {
      const auto it = env.find(w.substr(1));
      EXPECT_NE(it, env.end()) << w;
      if (it != env.end())
        for (const auto& part : words(it->second)) argv.push_back(part);
    } else {
      EXPECT_EQ(w.find('$'), std::string::npos) << "an expansion this test does not model: " << w;
      argv.push_back(w);
    }
  }
  return argv;
}

using imulab::testing::ScratchDir;

}  // namespace

TEST(SystemdUnit, TheDefaultsInTheUnitAreTheOptionsFilesAndTheServiceIsAsSpecified) {
  const std::string unit = slurp(IMULAB_UNIT_FILE);
  ASSERT_FALSE(unit.empty()) << IMULAB_UNIT_FILE;
  EXPECT_EQ(unit_environment(unit), env_file(IMULAB_ENV_FILE));
  const auto one = [&](const std::string& key) {
    const auto v = service_values(unit, key);
    EXPECT_EQ(v.size(), 1u) << key;
    return v.empty() ? std::string() : v.front();
  };
  EXPECT_EQ(one("User"), "imulab");
  EXPECT_EQ(one("SupplementaryGroups"), "i2c");
  EXPECT_EQ(one("StateDirectory"), "imulab");
  EXPECT_EQ(one("Restart"), "on-failure");
  EXPECT_EQ(one("EnvironmentFile"), "-/etc/default/imulab-record");
  EXPECT_EQ(one("LimitMEMLOCK"), "infinity");
  // The loop's priority must be within the limit the unit grants.
  const auto env = env_file(IMULAB_ENV_FILE);
  const auto rt = words(env.at("IMULAB_REALTIME"));
  ASSERT_EQ(rt.size(), 3u);
  EXPECT_EQ(rt[0], "--fifo-priority");
  EXPECT_LE(std::stoi(rt[1]), std::stoi(one("LimitRTPRIO")));
  EXPECT_EQ(rt[2], "--mlock");
  // The files go under the state directory the unit creates.
  EXPECT_EQ(env.at("IMULAB_OUTPUT").rfind("/var/lib/" + one("StateDirectory") + "/", 0), 0u);
  // The user systemd-sysusers creates is the unit's, in the unit's group.
  const std::string sysusers = slurp(IMULAB_SYSUSERS_FILE);
  EXPECT_NE(sysusers.find("\nu imulab "), std::string::npos) << sysusers;
  EXPECT_NE(sysusers.find("\nm imulab i2c"), std::string::npos) << sysusers;
}

TEST(SystemdUnit, ExecStartWithTheOptionsFilesValuesIsAcceptedByImulabRecord) {
  const std::string unit = slurp(IMULAB_UNIT_FILE);
  const auto exec = service_values(unit, "ExecStart");
  ASSERT_EQ(exec.size(), 1u);
  auto env = env_file(IMULAB_ENV_FILE);
  // What differs here from a Pi: no stick on an I2C adapter (the emulator,
  // paced by the wall clock so the SCHED_FIFO loop sleeps between periods),
  // and a writable folder instead of /var/lib/imulab.
  const ScratchDir dir("imulab_systemd_exec");
  ASSERT_EQ(env.at("IMULAB_BUS"), "auto");
  env["IMULAB_BUS"] = "sim";
  env["IMULAB_OUTPUT"] = dir + "/" + fs::path(env.at("IMULAB_OUTPUT")).filename().string();
  ASSERT_EQ(env.at("IMULAB_OPTIONS"), "");
  env["IMULAB_OPTIONS"] = "--realtime";
  auto argv = expand_exec_start(exec.front(), env);
  ASSERT_GE(argv.size(), 2u);
  EXPECT_EQ(argv[0], IMULAB_INSTALLED_BIN);
  argv[0] = imulab_binary();
  // SIGINT after 2 s (handled as SIGTERM is: systemctl stop).
  auto r = run_command(argv, {}, 2000);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto parts = imulab::record::list_parts(env.at("IMULAB_OUTPUT"));
  ASSERT_TRUE(parts.ok());
  ASSERT_EQ(parts->size(), 1u) << r.err;  // hourly parts
  auto rec = imulab::record::RecordingReader::open(parts->front().path);
  ASSERT_TRUE(rec.ok());
  EXPECT_TRUE(rec->recovery().complete()) << rec->recovery().to_string();
  // About 1.5 s at 100 Hz after start-up.
  EXPECT_GT(rec->samples(imulab::record::SensorId::Accel).size(), 50u);
  EXPECT_NE(r.err.find("writing " + parts->front().path), std::string::npos) << r.err;
  // What the real-time request got is in the journal at the start, not only at the stop.
  auto fifo = r.err.find("the loop runs SCHED_FIFO at priority 80");
  if (fifo == std::string::npos) fifo = r.err.find("SCHED_FIFO priority 80 not applied");
  ASSERT_NE(fifo, std::string::npos) << r.err;
  EXPECT_LT(fifo, r.err.find("wake-up lateness")) << r.err;
}

TEST(SystemdUnit, SystemdAnalyzeVerifyAcceptsTheUnit) {
  const char* tool = "/usr/bin/systemd-analyze";
  ASSERT_EQ(::access(tool, X_OK), 0) << "no " << tool << ": scripts/install-deps installs Debian's systemd";
  // verify checks that ExecStart's program exists: point it at the build's.
  const ScratchDir dir("imulab_systemd_verify");
  std::string unit = slurp(IMULAB_UNIT_FILE);
  const auto at = unit.find(IMULAB_INSTALLED_BIN);
  ASSERT_NE(at, std::string::npos);
  unit.replace(at, std::string(IMULAB_INSTALLED_BIN).size(), imulab_binary());
  const std::string path = dir + "/imulab-record.service";
  std::ofstream(path) << unit;
  auto r = run_command({tool, "verify", "--man=no", path});
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  // Any complaint about our unit names it; others (the host's units) do not matter here.
  for (const auto& line : lines_of(r.out + r.err))
    EXPECT_EQ(line.find("imulab-record.service"), std::string::npos) << line;
}

TEST(SystemdUnit, SystemdSysusersCreatesTheUserInGroupI2c) {
  const char* tool = "/usr/bin/systemd-sysusers";
  ASSERT_EQ(::access(tool, X_OK), 0) << "no " << tool << ": scripts/install-deps installs Debian's systemd";
  // --dry-run into an empty root: what it would create on a fresh card.
  const ScratchDir root("imulab_sysusers");
  fs::create_directories(root + "/etc");
  auto r = run_command({tool, "--dry-run", "--root=" + root.path(), IMULAB_SYSUSERS_FILE});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const std::string said = r.out + r.err;
  EXPECT_NE(said.find("Creating user 'imulab'"), std::string::npos) << said;
  EXPECT_NE(said.find("Creating group 'i2c'"), std::string::npos) << said;  // made when the system has none
  EXPECT_EQ(said.find("imulab.sysusers:"), std::string::npos) << said;       // no complaint about a line
}
