// imulab serve: the live view in the browser (issue 7). Acquisition on the
// stick (or its emulation, in real time) through the same loop and the same
// processing as `imulab run`, or a recording played back (--replay), streamed
// over WebSocket to the embedded page (web/src/serve, src/serve/PROTOCOL.md).
#include <atomic>
#include <cstdio>
#include <thread>

#include "commands.hpp"
#include "fusion/registry.hpp"
#include "record/reader.hpp"
#include "replay/chip_description.hpp"
#include "replay/replay.hpp"
#include "runtime/stop_signal.hpp"
#include "serve/motion.hpp"
#include "serve/protocol.hpp"
#include "serve/replay_player.hpp"
#include "serve/server.hpp"
#include "serve/stream.hpp"
#include "session.hpp"

namespace imulab::app {
namespace {

struct ServeOptions {
  BusOptions bus;
  DriverOptions drivers;
  ProcessingOptions processing;
  std::string bind = "127.0.0.1";
  int port = 8080;
  std::string replay;
  std::string motion = "tumble";
  std::optional<double> duration_s;
  bool no_calibration = false;
};

serve::ServerCounts counts_of(const serve::Server& server) {
  const serve::ServerStats s = server.stats();
  return {s.clients, s.frames_dropped};
}

// Control messages: ping always; play/pause/seek/speed with a replay only.
std::optional<std::string> answer(std::string_view text, serve::ReplayPlayer* player, Clock& clock) {
  auto m = serve::parse_client_message(text);
  if (!m) return serve::error_json(m.error().message);
  using K = serve::ClientMessage::Kind;
  if (m->kind == K::Ping) return serve::pong_json(m->value, to_seconds(clock.now()));
  if (player == nullptr) return serve::error_json("message refused: this is a live stream, not a replay: no play, pause, seek or speed");
  switch (m->kind) {
    case K::Play: return player->play();
    case K::Pause: return player->pause();
    case K::Seek: return player->seek(m->value);
    case K::Speed: return player->set_speed(m->value);
    case K::Ping: break;
  }
  return std::nullopt;
}

Result<std::unique_ptr<serve::Server>> start_server(const ServeOptions& o, serve::Handlers handlers) {
  serve::ServerOptions so;
  so.bind = o.bind;
  so.port = static_cast<uint16_t>(o.port);
  auto server = serve::Server::start(so, std::move(handlers));
  if (!server) return server;
  // The one line a script (and the browser tests) read to find the page.
  std::fprintf(stderr, "imulab serve: http://%s:%u/ (Ctrl-C stops)\n", (*server)->address().c_str(),
               static_cast<unsigned>((*server)->port()));
  return server;
}

void print_server_summary(const serve::Server& server) {
  const serve::ServerStats s = server.stats();
  std::fprintf(stderr,
               "imulab serve: %llu clients served, %llu messages broadcast, %llu dropped for slow clients, "
               "%llu HTTP requests (%llu not found)\n",
               static_cast<unsigned long long>(s.clients_total), static_cast<unsigned long long>(s.frames_broadcast),
               static_cast<unsigned long long>(s.frames_dropped), static_cast<unsigned long long>(s.http_requests),
               static_cast<unsigned long long>(s.http_not_found));
}

int run_live_serve(const ServeOptions& o) {
  std::optional<LoadedCalibration> calibration;
  if (!o.processing.calibration_path.empty()) {
    auto c = load_calibration_option(o.processing.calibration_path);
    if (!c) return report_failure("serve", c.error());
    calibration = std::move(*c);
  }
  BusOptions bus = o.bus;
  bus.realtime = true;  // a live view runs on the wall clock, the emulator too
  auto drivers = stick_driver_config(o.drivers);
  if (!drivers) return report_failure("serve", drivers.error());
  auto session = Session::open(bus);
  if (!session) return report_failure("serve", session.error());
  Session& s = **session;
  if (s.stick() != nullptr && o.bus.turn.empty() && o.motion == "tumble") {
    s.stick()->physics().set_motion(std::make_shared<serve::SlowTumble>());
    std::fprintf(stderr, "imulab serve: the emulated board tumbles slowly (--motion still: it lies still)\n");
  }
  const devices::ProbeReport probe = devices::probe_sensor_stick(s.bus());
  std::vector<std::string> notes;
  auto stick = devices::SensorStick::open(s.bus(), s.clock(), probe, *drivers, notes);
  for (const auto& n : notes) std::fprintf(stderr, "imulab serve: %s\n", n.c_str());
  if (!stick) return report_failure("serve", stick.error());

  // The gyro period and declination exactly as `imulab run` takes them.
  record::Header header;
  header.extra.emplace_back(replay::kScheduleKey, replay::schedule_name(runtime::Schedule::WhenDue));
  header.chips = replay::describe_chips(s.bus(), probe, **stick);
  auto gyro_period_s = gyro_sample_period_s(header);
  if (!gyro_period_s) return report_failure("serve", gyro_period_s.error());
  const double declination =
      resolve_declination(o.processing, s.stick() != nullptr ? &s.stick()->config() : nullptr, "serve");
  auto processor = make_processor(o.processing, *gyro_period_s, declination,
                                  calibration ? calibration->file : calib::CalibrationFile{});
  if (!processor) return report_failure("serve", processor.error());

  serve::StreamInfo info;
  info.source = s.emulated() ? "emulator" : "hardware";
  info.description = s.description();
  info.method = o.processing.method;
  info.filter = o.processing.fusion_filter;
  info.calibrated = calibration.has_value();
  auto& st = **stick;
  info.sensors[devices::sensor_index(devices::SensorId::Accel)] = st.has_accel();
  info.sensors[devices::sensor_index(devices::SensorId::Mag)] = st.has_mag();
  info.sensors[devices::sensor_index(devices::SensorId::Gyro)] = st.has_gyro();

  auto signals = runtime::ScopedStopSignals::install();
  if (!signals) return report_failure("serve", signals.error());
  Clock& clock = s.clock();  // real time (bus.realtime): its offset to CLOCK_REALTIME is meaningful
  serve::Handlers handlers;
  // The offset read at each connection, so the page maps t_s to its own clock (PROTOCOL.md).
  handlers.hello = [info, &clock] { return serve::hello_json(info, serve::realtime_offset_s(clock)); };
  handlers.on_message = [&clock](std::string_view text) { return answer(text, nullptr, clock); };
  auto server = start_server(o, std::move(handlers));
  if (!server) return report_failure("serve", server.error());

  serve::LiveOptions lo;
  if (o.duration_s) lo.duration = from_seconds(*o.duration_s);
  serve::Server& srv = **server;
  auto result = serve::run_live(
      clock, {st.accel(), st.gyro(), st.hmc5883l(), st.qmc5883l()}, std::move(*processor), o.processing.fusion_filter, lo,
      [&srv](std::string frame) { srv.broadcast(std::move(frame)); }, [&srv] { return counts_of(srv); });
  srv.stop();
  if (!result) return report_failure("serve", result.error());
  for (const auto& w : result->loop.realtime.warnings) std::fprintf(stderr, "imulab serve: %s\n", w.c_str());
  std::fprintf(stderr, "%s", runtime::to_text(result->loop).c_str());
  for (auto sensor : devices::kAllSensors) {
    const auto& sc = result->counters[sensor];
    if (sc.samples == 0 && sc.errors == 0) continue;
    std::fprintf(stderr, "imulab serve: %s: %llu samples, %llu dropped, %llu errors\n", devices::sensor_name(sensor),
                 static_cast<unsigned long long>(sc.samples), static_cast<unsigned long long>(sc.dropped),
                 static_cast<unsigned long long>(sc.errors));
  }
  print_server_summary(srv);
  return kExitOk;
}

int run_replay_serve(const ServeOptions& o) {
  auto reader = record::RecordingReader::open(o.replay);
  if (!reader) return report_failure("serve", reader.error());
  if (!reader->recovery().complete()) std::fprintf(stderr, "imulab serve: %s", reader->recovery().to_string().c_str());
  const record::Header& header = reader->header();
  // The calibration and declination as `imulab replay` takes them.
  calib::CalibrationFile calibration;
  bool calibrated = false;
  if (!o.processing.calibration_path.empty()) {
    auto c = load_calibration_option(o.processing.calibration_path);
    if (!c) return report_failure("serve", c.error());
    calibration = std::move(c->file);
    calibrated = true;
  } else if (!header.calibration_toml.empty() && !o.no_calibration) {
    auto c = calib::parse_calibration(header.calibration_toml, o.replay + " (header calibration " + header.calibration_id + ")");
    if (!c) return report_failure("serve", c.error());
    calibration = std::move(*c);
    calibrated = true;
    std::fprintf(stderr, "imulab serve: calibration from the recording's header: %s\n", header.calibration_id.c_str());
  }
  std::optional<sim::StickConfig> scenario;
  if (header.emulated && !o.processing.declination_deg) {
    auto c = sim::parse_stick_config(header.scenario_toml, o.replay + " (header scenario)");
    if (!c) return report_failure("serve", c.error());
    scenario = std::move(*c);
  }
  const double declination = resolve_declination(o.processing, scenario ? &*scenario : nullptr, "serve");
  auto gyro_period_s = gyro_sample_period_s(header);
  if (!gyro_period_s) return report_failure("serve", gyro_period_s.error());
  const ProcessingOptions processing = o.processing;
  const std::string filter = o.processing.fusion_filter;
  const double period = *gyro_period_s;
  auto make = [processing, period, declination, calibration] {
    return make_processor(processing, period, declination, calibration);
  };
  auto player = serve::ReplayPlayer::create(reader->samples(), make, filter);
  if (!player) return report_failure("serve", player.error());

  serve::StreamInfo info;
  info.source = "replay";
  info.description = o.replay;
  info.method = o.processing.method;
  info.filter = o.processing.fusion_filter;
  info.calibrated = calibrated;
  info.replay_duration_s = (*player)->duration_s();
  for (auto sensor : devices::kAllSensors) info.sensors[devices::sensor_index(sensor)] = header.chip(sensor) != nullptr;

  auto signals = runtime::ScopedStopSignals::install();
  if (!signals) return report_failure("serve", signals.error());
  MonotonicClock clock;
  serve::ReplayPlayer* p = player->get();
  serve::Handlers handlers;
  handlers.hello = [info] { return serve::hello_json(info); };
  handlers.on_message = [p, &clock](std::string_view text) { return answer(text, p, clock); };
  auto server = start_server(o, std::move(handlers));
  if (!server) return report_failure("serve", server.error());
  serve::Server& srv = **server;
  const Nanos end = o.duration_s ? clock.now() + from_seconds(*o.duration_s) : Nanos::max();
  p->run([&] { return !runtime::stop_requested() && clock.now() < end; },
         [&srv](std::string frame) { srv.broadcast(std::move(frame)); }, [&srv] { return counts_of(srv); });
  srv.stop();
  const serve::ReplayState state = p->state();
  std::fprintf(stderr, "imulab serve: replay of %s stopped at %.3f s of %.3f s, %llu frames\n", o.replay.c_str(),
               state.position_s, state.duration_s, static_cast<unsigned long long>(p->frames()));
  print_server_summary(srv);
  return kExitOk;
}

}  // namespace

void add_serve_command(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("serve", "The live view in a browser: the board in 3D, plots, calibration, loop health");
  cmd->footer(
      "Starts the acquisition loop of imulab run (each chip at its own rate; the emulator runs in real\n"
      "time) and a web server, then open the address it prints (http://127.0.0.1:8080/ by default) in a\n"
      "browser. The page needs no network: everything it uses is inside imulab. It shows\n"
      "  - the board in 3D, its x/y/z axes marked as on the Sensor Stick, turned by the fused orientation\n"
      "    of --fusion (default ekf), and beside it the per-sensor angles of the thesis (accelerometer tilt, magnetometer\n"
      "    heading, gyro angles) so you see how they differ from the fusion and from each other;\n"
      "  - strip charts of the nine axes (m/s², µT, rad/s) and of the angles, with pause and a time window;\n"
      "  - the magnetometer's points on the sphere with coverage, measured against corrected (with\n"
      "    --calibration, or the page's own min/max fit): the ellipse becoming a circle (thesis Figs. 8-9);\n"
      "  - loop health: wake-up lateness histogram, overruns, I2C errors, saturated samples, frames lost.\n"
      "On the emulator the board tumbles slowly (--motion tumble) so there is something to see; --turn\n"
      "AXIS,DPS puts it on a turntable instead, --motion still leaves it at --attitude.\n"
      "--replay FILE plays a recording (imulab record) instead, with play / pause / seek / speed on the\n"
      "page (shared by every open page), through the same processing as imulab replay. A replay\n"
      "starts paused at 0 s: press Play on the page (or send a play control) to start it.\n"
      "The server listens on 127.0.0.1 only unless --bind says otherwise (the stream is not meant for\n"
      "an untrusted network: there is no authentication). Other programs can read the stream too:\n"
      "ws://HOST:PORT/ws, JSON messages described in src/serve/PROTOCOL.md. A slow page loses frames,\n"
      "it never slows the acquisition. Ctrl-C stops cleanly and prints the loop's timing summary.\n"
      "Example: imulab serve --bus sim --fusion madgwick --port 8081");
  auto o = std::make_shared<ServeOptions>();
  o->processing.fusion_filter = "ekf";  // the most accurate on the emulator's truth (src/fusion/README.md table)
  add_bus_options(*cmd, o->bus);
  add_driver_options(*cmd, o->drivers);
  add_processing_options(*cmd, o->processing);
  if (auto* fusion = cmd->get_option_no_throw("--fusion"))  // the 3D board always turns with some filter
    fusion->capture_default_str();
  cmd->add_option("--port", o->port, "TCP port (0: any free one, printed)")->check(CLI::Range(0, 65535))->capture_default_str();
  cmd->add_option("--bind", o->bind, "Address to listen on (0.0.0.0: every interface; no authentication)")
      ->capture_default_str();
  cmd->add_option("--replay", o->replay, "Play this recording instead of acquiring")
      ->type_name("FILE")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--no-calibration", o->no_calibration, "--replay: apply no calibration, not even the recording's own");
  cmd->add_option("--motion", o->motion, "Emulated board: tumble (slowly, forever) | still")
      ->check(CLI::IsMember({"tumble", "still"}))
      ->capture_default_str();
  cmd->add_option("--duration", o->duration_s, "Stop after this many seconds (default: at Ctrl-C)")
      ->check(CLI::Range(0.01, 1e7));
  cmd->callback([o, &exit_code] { exit_code = o->replay.empty() ? run_live_serve(*o) : run_replay_serve(*o); });
}

}  // namespace imulab::app
