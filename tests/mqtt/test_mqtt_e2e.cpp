// imulab run --publish and imulab record --subscribe through a real
// Mosquitto broker that the test starts on loopback: the subscriber's
// recording holds every sample the publisher's acquisition made, value for
// value (against a plain `imulab record` of the same seed), and a broker
// restart mid-stream at QoS 1 loses nothing (PAYLOAD.md, "Delivery").
#include <arpa/inet.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <pwd.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "record/reader.hpp"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

std::string imulab() { return std::string(IMULAB_BINARY_DIR) + "/apps/imulab/imulab"; }

std::string mosquitto_binary() {
  for (const char* p : {"/usr/sbin/mosquitto", "/usr/bin/mosquitto", "/usr/local/sbin/mosquitto"})
    if (fs::exists(p)) return p;
  return "";
}

int free_port() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t n = sizeof a;
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &n);
  close(fd);
  return ntohs(a.sin_port);
}

bool port_open(int port) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(static_cast<uint16_t>(port));
  const bool ok = connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
  close(fd);
  return ok;
}

// A child with stdout and stderr in files.
struct Child {
  pid_t pid = -1;
  std::string out, err;
};
Child spawn(const std::vector<std::string>& argv, const std::string& out, const std::string& err) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  Child c{-1, out, err};
  if (posix_spawn(&c.pid, args[0], &fa, nullptr, args.data(), environ) != 0) c.pid = -1;
  posix_spawn_file_actions_destroy(&fa);
  return c;
}
// Exit status, or -1 if it has not ended within `timeout` (then killed).
int wait_for(Child& c, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  int status = 0;
  while (std::chrono::steady_clock::now() < end) {
    if (waitpid(c.pid, &status, WNOHANG) == c.pid) {
      c.pid = -1;
      return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    }
    std::this_thread::sleep_for(20ms);
  }
  kill(c.pid, SIGKILL);
  waitpid(c.pid, &status, 0);
  c.pid = -1;
  return -1;
}
std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}
bool wait_text(const std::string& path, const std::string& text, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (slurp(path).find(text) != std::string::npos) return true;
    std::this_thread::sleep_for(20ms);
  }
  return false;
}

std::string current_user() {
  const passwd* pw = getpwuid(geteuid());
  return pw != nullptr ? pw->pw_name : "root";
}

class Broker {
 public:
  Broker(const fs::path& dir, int port) : dir_(dir), port_(port) {
    std::ofstream conf(dir / "mosquitto.conf");
    conf << "listener " << port << " 127.0.0.1\n"
         << "allow_anonymous true\n"
         // Started as root, mosquitto drops to user "mosquitto", which cannot
         // write this directory (root's, 0755): every save then fails with
         // "Permission denied" and a restart loses what was queued (the cause
         // of the first restart test's flakiness). Run it as whoever we are.
         << "user " << current_user() << "\n"
         << "persistence true\n"  // sessions and queued QoS 1 messages survive a restart (saved on SIGTERM)
         << "persistence_location " << dir.string() << "/\n"
         << "max_queued_messages 0\n";  // no per-client queue limit: the test measures ours
  }
  ~Broker() { stop(); }
  bool start() {
    child_ = spawn({binary_, "-c", (dir_ / "mosquitto.conf").string()}, (dir_ / "broker.out").string(),
                   (dir_ / ("broker" + std::to_string(++starts_) + ".log")).string());
    for (int i = 0; i < 250 && child_.pid > 0; ++i) {
      if (port_open(port_)) return true;
      std::this_thread::sleep_for(20ms);
    }
    return false;
  }
  void stop() {  // SIGTERM: mosquitto writes its persistence file and exits
    if (child_.pid <= 0) return;
    kill(child_.pid, SIGTERM);
    wait_for(child_, 10s);
  }
  // Everything the broker logged, all its starts.
  std::string log() const {
    std::string all;
    for (int i = 1; i <= starts_; ++i) all += slurp((dir_ / ("broker" + std::to_string(i) + ".log")).string());
    return all;
  }
  std::string binary_ = mosquitto_binary();

 private:
  fs::path dir_;
  int port_;
  int starts_ = 0;
  Child child_;
};

struct Dir {
  fs::path path;
  explicit Dir(const std::string& name) {
    path = fs::temp_directory_path() / ("imulab_mqtt_" + name + "_" + std::to_string(getpid()));
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~Dir() {
    if (!::testing::Test::HasFailure()) fs::remove_all(path);
  }
};

uint64_t number_after(const std::string& text, const std::string& pattern) {
  std::smatch m;
  if (!std::regex_search(text, m, std::regex(pattern))) return UINT64_MAX;
  return std::stoull(m[1]);
}

TEST(MqttEndToEnd, BrokerIsInstalled) {
  ASSERT_FALSE(mosquitto_binary().empty())
      << "mosquitto (the MQTT broker these tests start) is not installed: run scripts/install-deps";
}

// Virtual time, binary payload: the subscriber's file equals a local
// recording of the same seed, sample for sample.
TEST(MqttEndToEnd, SubscriberRecordsEverySampleOfThePublisher) {
  ASSERT_FALSE(mosquitto_binary().empty()) << "mosquitto is not installed: run scripts/install-deps";
  Dir d("same");
  const int port = free_port();
  Broker broker(d.path, port);
  ASSERT_TRUE(broker.start()) << slurp((d.path / "broker1.log").string());
  const std::string url = "mqtt://127.0.0.1:" + std::to_string(port) + "/lab/stick1";
  const std::string sub_file = (d.path / "sub.imrec").string();
  Child sub = spawn({imulab(), "record", "--subscribe", url, "-o", sub_file, "--duration", "60"},
                    (d.path / "sub.out").string(), (d.path / "sub.err").string());
  ASSERT_TRUE(wait_text(sub.err, "subscribed", 5s)) << slurp(sub.err);
  std::this_thread::sleep_for(300ms);  // its SUBSCRIBE follows the CONNACK
  Child pub = spawn({imulab(), "run", "--bus", "sim", "--seed", "7", "--duration", "5", "--display", "100",
                     "--publish", url + "?format=binary"},
                    (d.path / "pub.out").string(), (d.path / "pub.err").string());
  ASSERT_EQ(wait_for(pub, 60s), 0) << slurp(pub.err);
  ASSERT_EQ(wait_for(sub, 20s), 0) << slurp(sub.err) << slurp(pub.err);
  const std::string pub_err = slurp(pub.err);
  EXPECT_NE(pub_err.find(" 0 dropped (queue full), 0 refused"), std::string::npos) << pub_err;

  const std::string ref_file = (d.path / "ref.imrec").string();
  Child ref = spawn({imulab(), "record", "--bus", "sim", "--seed", "7", "--duration", "5", "-o", ref_file},
                    (d.path / "ref.out").string(), (d.path / "ref.err").string());
  ASSERT_EQ(wait_for(ref, 60s), 0) << slurp(ref.err);

  auto a = imulab::record::RecordingReader::open(sub_file);
  auto b = imulab::record::RecordingReader::open(ref_file);
  ASSERT_TRUE(a) << a.error().to_string();
  ASSERT_TRUE(b) << b.error().to_string();
  EXPECT_TRUE(a->recovery().complete());
  const auto sa = a->samples(), sb = b->samples();
  ASSERT_GT(sb.size(), 1000u);  // 5 s of 100 + 125 + 3 Hz
  // The recorder interleaves the sensors as the ring hands them out; the
  // subscriber as the broker does (per topic). Compare per sensor.
  for (auto sensor : imulab::devices::kAllSensors) {
    const auto x = a->samples(sensor), y = b->samples(sensor);
    ASSERT_EQ(x.size(), y.size()) << imulab::devices::sensor_name(sensor);
    size_t differ = 0;
    for (size_t i = 0; i < x.size(); ++i) differ += imulab::record::identical(x[i], y[i]) ? 0 : 1;
    EXPECT_EQ(differ, 0u) << imulab::devices::sensor_name(sensor);
    EXPECT_EQ(x.size(), number_after(pub_err, std::string(imulab::devices::sensor_name(sensor)) + ": (\\d+) samples"));
  }
  // The publisher's header travelled: the emulator's seed is in the file.
  EXPECT_TRUE(a->header().emulated);
  EXPECT_EQ(a->header().emulator_seed, 7u);
  EXPECT_NE(slurp(sub.err).find("stream ended cleanly"), std::string::npos) << slurp(sub.err);
}

std::vector<nlohmann::json> json_lines(const std::string& path) {
  std::vector<nlohmann::json> out;
  std::ifstream f(path);
  for (std::string line; std::getline(f, line);)
    if (!line.empty()) out.push_back(nlohmann::json::parse(line));
  return out;
}

// Virtual time, binary payload, --fusion vqf, the board still for 3 s and
// then turning at 2000 deg/s about z on top of a 500 deg/s gyro z bias
// (beyond the ITG-3200's +-2279 deg/s of counts: saturated samples from
// 3 s): every orientation the subscriber gets is, bit for bit, the one
// a separate local run of the same seed computes at that gyroscope sample;
// the final health message holds the run's summary (loop, per-sensor
// counts) and the saturation count equals the saturated samples recorded.
TEST(MqttEndToEnd, OrientationAndHealthArriveAsTheRunMadeThem) {
  ASSERT_FALSE(mosquitto_binary().empty()) << "mosquitto is not installed: run scripts/install-deps";
  Dir d("orientation");
  const int port = free_port();
  Broker broker(d.path, port);
  ASSERT_TRUE(broker.start()) << slurp((d.path / "broker1.log").string());
  const std::string url = "mqtt://127.0.0.1:" + std::to_string(port) + "/lab/stick3";
  const std::string sub_file = (d.path / "sub.imrec").string(), msgs = (d.path / "msgs.jsonl").string();
  Child sub = spawn({imulab(), "record", "--subscribe", url, "-o", sub_file, "--messages-out", msgs, "--duration", "60"},
                    (d.path / "sub.out").string(), (d.path / "sub.err").string());
  ASSERT_TRUE(wait_text(sub.err, "subscribed", 5s)) << slurp(sub.err);
  std::this_thread::sleep_for(300ms);
  const std::string sim_config = (d.path / "biased.toml").string();
  std::ofstream(sim_config) << "[errors]\ngyro_bias_dps = [0.0, 0.0, 500.0]\n";
  const std::vector<std::string> run = {imulab(), "run", "--bus", "sim", "--sim-config", sim_config, "--seed", "7",
                                        "--duration", "5", "--turn", "z,2000,3", "--fusion", "vqf"};
  auto with = [&](std::vector<std::string> extra) {
    std::vector<std::string> a = run;
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  };
  Child pub = spawn(with({"--stats", "--display", "100", "--publish", url + "?format=binary"}),
                    (d.path / "pub.out").string(), (d.path / "pub.err").string());
  ASSERT_EQ(wait_for(pub, 60s), 0) << slurp(pub.err);
  ASSERT_EQ(wait_for(sub, 20s), 0) << slurp(sub.err) << slurp(pub.err);
  Child ref = spawn(with({"--json", "--display", "0"}), (d.path / "ref.out").string(), (d.path / "ref.err").string());
  ASSERT_EQ(wait_for(ref, 60s), 0) << slurp(ref.err);
  const std::string pub_err = slurp(pub.err), sub_err = slurp(sub.err);

  // The local run's fused orientation after each gyroscope sample.
  std::vector<nlohmann::json> expected;
  for (auto& j : json_lines(ref.out))
    if (j["sensor"] == "gyroscope" && !j["fused"].is_null()) expected.push_back(j);
  ASSERT_GT(expected.size(), 500u);  // 5 s at 125 Hz
  std::vector<nlohmann::json> orientation, health;
  for (auto& j : json_lines(msgs)) (j["kind"] == "orientation" ? orientation : health).push_back(j["message"]);
  ASSERT_EQ(orientation.size(), expected.size()) << sub_err;
  size_t differ = 0;
  for (size_t i = 0; i < orientation.size(); ++i) {
    const auto& o = orientation[i];
    ASSERT_EQ(o["seq"].get<uint64_t>(), i);  // in order, each once
    EXPECT_EQ(o["frame"], "ENU");
    EXPECT_NEAR(o["t_ns"].get<int64_t>() * 1e-9, expected[i]["t_s"].get<double>(), 1e-12) << i;
    const auto& f = expected[i]["fused"];
    differ += o["q_wxyz"] == f["q_wxyz"] && o["gyro_bias_rad_s"] == f["gyro_bias_rad_s"] && o["flag_names"] == f["flags"]
                  ? 0
                  : 1;
  }
  EXPECT_EQ(differ, 0u);
  // The board turned: the last orientation is not the first (yaw changed).
  EXPECT_NE(orientation.front()["q_wxyz"], orientation.back()["q_wxyz"]);

  // Health: a message per second of sample time, then the final one.
  ASSERT_GE(health.size(), 5u) << sub_err;
  for (size_t i = 0; i < health.size(); ++i) {
    EXPECT_EQ(health[i]["seq"].get<uint64_t>(), i);
    EXPECT_EQ(health[i]["final"].get<bool>(), i + 1 == health.size()) << i;
    if (i > 0) EXPECT_GE(health[i]["loop"]["cycles"].get<uint64_t>(), health[i - 1]["loop"]["cycles"].get<uint64_t>());
  }
  EXPECT_GT(health[health.size() - 2]["loop"]["cycles"].get<uint64_t>(), 0u);  // live counts, not zeros
  const auto& fin = health.back();
  EXPECT_EQ(fin["loop"]["cycles"].get<uint64_t>(), number_after(pub_err, "(\\d+) cycles in")) << pub_err;
  EXPECT_EQ(fin["loop"]["overruns"].get<uint64_t>(), number_after(pub_err, "overruns (\\d+),")) << pub_err;
  EXPECT_EQ(fin["loop"]["skipped_periods"].get<uint64_t>(), number_after(pub_err, "skipped periods (\\d+)")) << pub_err;
  auto rec = imulab::record::RecordingReader::open(sub_file);
  ASSERT_TRUE(rec) << rec.error().to_string();
  for (auto sensor : imulab::devices::kAllSensors) {
    const std::string name = imulab::devices::sensor_name(sensor);
    const auto& h = fin["sensors"][name];
    EXPECT_EQ(h["samples"].get<uint64_t>(), number_after(pub_err, name + ": (\\d+) samples")) << name;
    EXPECT_EQ(h["dropped"].get<uint64_t>(), number_after(pub_err, name + ": \\d+ samples, (\\d+) dropped")) << name;
    EXPECT_EQ(h["errors"].get<uint64_t>(), number_after(pub_err, name + ": \\d+ samples, \\d+ dropped, (\\d+) errors"))
        << name;
    uint64_t saturated = 0;
    for (const auto& x : rec->samples(sensor)) saturated += (x.sample.flags & 7u) != 0 ? 1 : 0;
    EXPECT_EQ(h["counters"]["saturated"].get<uint64_t>(), saturated) << name;
    if (sensor == imulab::devices::SensorId::Gyro) EXPECT_GT(saturated, 100u);  // 2 s at 2500 deg/s: 250 samples
  }
  EXPECT_NE(sub_err.find("orientation: " + std::to_string(expected.size()) + " messages, 0 missing"), std::string::npos)
      << sub_err;
}

// imulab record --publish with --fusion, JSON payload: the orientation
// stream is the fused orientation that the same record's --angles-out
// writes at each gyroscope sample, number for number.
TEST(MqttEndToEnd, RecordPublishesTheOrientationItsAnglesOutHolds) {
  ASSERT_FALSE(mosquitto_binary().empty()) << "mosquitto is not installed: run scripts/install-deps";
  Dir d("record_fusion");
  const int port = free_port();
  Broker broker(d.path, port);
  ASSERT_TRUE(broker.start()) << slurp((d.path / "broker1.log").string());
  const std::string url = "mqtt://127.0.0.1:" + std::to_string(port) + "/lab/stick4";
  const std::string msgs = (d.path / "msgs.jsonl").string(), angles = (d.path / "angles.jsonl").string();
  Child sub = spawn({imulab(), "record", "--subscribe", url, "-o", (d.path / "sub.imrec").string(), "--messages-out",
                     msgs, "--duration", "60"},
                    (d.path / "sub.out").string(), (d.path / "sub.err").string());
  ASSERT_TRUE(wait_text(sub.err, "subscribed", 5s)) << slurp(sub.err);
  std::this_thread::sleep_for(300ms);
  Child pub = spawn({imulab(), "record", "--bus", "sim", "--seed", "3", "--duration", "3", "--turn", "x,30",
                     "--fusion", "madgwick", "-o", (d.path / "rec.imrec").string(), "--angles-out", angles,
                     "--display", "0", "--publish", url},
                    (d.path / "pub.out").string(), (d.path / "pub.err").string());
  ASSERT_EQ(wait_for(pub, 60s), 0) << slurp(pub.err);
  ASSERT_EQ(wait_for(sub, 20s), 0) << slurp(sub.err) << slurp(pub.err);
  std::vector<nlohmann::json> expected, got;
  for (auto& j : json_lines(angles))
    if (j["sensor"] == "gyroscope" && !j["fused"].is_null()) expected.push_back(j["fused"]);
  for (auto& j : json_lines(msgs))
    if (j["kind"] == "orientation") got.push_back(j["message"]);
  ASSERT_GT(expected.size(), 300u);  // 3 s at 125 Hz
  ASSERT_EQ(got.size(), expected.size()) << slurp(sub.err);
  size_t differ = 0;
  for (size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i]["filter"], "madgwick");
    differ += got[i]["q_wxyz"] == expected[i]["q_wxyz"] && got[i]["roll_deg"] == expected[i]["roll_deg"] &&
                      got[i]["heading_deg"] == expected[i]["heading_deg"]
                  ? 0
                  : 1;
  }
  EXPECT_EQ(differ, 0u);
}

// Real time, JSON payload, the broker stopped (SIGTERM: it saves its
// persistence file) and restarted on the same port mid-stream: at QoS 1,
// with the broker's persistence (Broker above) and the subscriber's
// persistent session, nothing is lost -- every sample the acquisition made
// is in the subscriber's file, seq contiguous, in time order, and the
// subscriber exits 0. Redeliveries are allowed (skipped by seq).
TEST(MqttEndToEnd, BrokerRestartMidStreamLosesNothingAtQos1) {
  ASSERT_FALSE(mosquitto_binary().empty()) << "mosquitto is not installed: run scripts/install-deps";
  Dir d("restart");
  const int port = free_port();
  Broker broker(d.path, port);
  ASSERT_TRUE(broker.start());
  const std::string url = "mqtt://127.0.0.1:" + std::to_string(port) + "/lab/stick2";
  const std::string sub_file = (d.path / "sub.imrec").string();
  Child sub = spawn({imulab(), "record", "--subscribe", url, "-o", sub_file, "--duration", "60"},
                    (d.path / "sub.out").string(), (d.path / "sub.err").string());
  ASSERT_TRUE(wait_text(sub.err, "subscribed", 5s)) << slurp(sub.err);
  std::this_thread::sleep_for(300ms);
  Child pub = spawn({imulab(), "run", "--bus", "sim", "--seed", "11", "--realtime", "--duration", "8", "--display",
                     "100", "--publish", url},
                    (d.path / "pub.out").string(), (d.path / "pub.err").string());
  std::this_thread::sleep_for(2s);
  broker.stop();
  std::this_thread::sleep_for(1s);  // the broker is away: the publisher keeps acquiring and queueing
  ASSERT_TRUE(broker.start()) << "restart on port " << port;
  // It saved its state on SIGTERM, and found it again.
  EXPECT_NE(broker.log().find("Saving in-memory database"), std::string::npos) << broker.log();
  EXPECT_EQ(broker.log().find("Error"), std::string::npos) << broker.log();
  ASSERT_EQ(wait_for(pub, 40s), 0) << slurp(pub.err);
  const int sub_status = wait_for(sub, 30s);
  const std::string pub_err = slurp(pub.err), sub_err = slurp(sub.err);
  EXPECT_EQ(sub_status, 0) << sub_err << pub_err;  // 0 only on a clean end with nothing missing
  EXPECT_GE(number_after(pub_err, "(\\d+) reconnects"), 1u) << pub_err;
  EXPECT_NE(pub_err.find(" 0 dropped (queue full), 0 refused"), std::string::npos) << pub_err;
  EXPECT_EQ(pub_err.find("gave up"), std::string::npos) << pub_err;
  auto a = imulab::record::RecordingReader::open(sub_file);
  ASSERT_TRUE(a) << a.error().to_string();
  for (auto sensor : imulab::devices::kAllSensors) {
    const std::string name = imulab::devices::sensor_name(sensor);
    const uint64_t acquired = number_after(pub_err, name + ": (\\d+) samples");
    ASSERT_NE(acquired, UINT64_MAX) << pub_err;
    const auto x = a->samples(sensor);
    EXPECT_EQ(x.size(), acquired) << name << "\n" << sub_err << pub_err;
    EXPECT_EQ(number_after(sub_err, name + ": \\d+ samples, (\\d+) missing"), 0u) << name << "\n" << sub_err;
    for (size_t i = 1; i < x.size(); ++i) ASSERT_LT(x[i - 1].sample.t, x[i].sample.t) << name << " at " << i;
  }
  EXPECT_NE(sub_err.find("stream ended cleanly"), std::string::npos) << sub_err;
}

}  // namespace
