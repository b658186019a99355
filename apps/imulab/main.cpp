// imulab: acquire, calibrate and study the SparkFun 9DOF Sensor Stick
// (ADXL345, HMC5883L, ITG-3200) on Linux I2C, or on its emulation.
#include <CLI/CLI.hpp>

#include "commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "imulab: the ADXL345 + HMC5883L + ITG-3200 sensor stick (SparkFun SEN-10724, GY-85) on Linux I2C.\n"
      "Without /dev/i2c-1 every command runs on a register-level emulation of the same chips.\n"
      "Units: accelerations m/s², fields µT, rates rad/s and °/s, temperatures °C, times s.",
      "imulab"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "imulab 0.1.0");
  int exit_code = imulab::app::kExitOk;
  imulab::app::add_probe_command(app, exit_code);
  imulab::app::add_read_command(app, exit_code);
  imulab::app::add_angles_command(app, exit_code);
  imulab::app::add_calibrate_command(app, exit_code);
  imulab::app::add_record_commands(app, exit_code);
  imulab::app::add_replay_command(app, exit_code);
  imulab::app::add_selftest_command(app, exit_code);
  imulab::app::add_eval_command(app, exit_code);
  imulab::app::add_allan_command(app, exit_code);
  imulab::app::add_study_command(app, exit_code);
  imulab::app::add_serve_command(app, exit_code);
  imulab::app::add_emulate_command(app, exit_code, argv[0]);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : imulab::app::kExitUsage;
  }
  return exit_code;
}
