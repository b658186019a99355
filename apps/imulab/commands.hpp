// One function a subcommand: each registers its options on the app and a
// callback that sets the process exit code.
#pragma once

#include <CLI/CLI.hpp>

#include "core/result.hpp"

namespace imulab::app {

void add_probe_command(CLI::App& app, int& exit_code);
void add_read_command(CLI::App& app, int& exit_code);
void add_selftest_command(CLI::App& app, int& exit_code);
void add_angles_command(CLI::App& app, int& exit_code);
void add_calibrate_command(CLI::App& app, int& exit_code);
void add_record_commands(CLI::App& app, int& exit_code);  // record, run, export
void add_replay_command(CLI::App& app, int& exit_code);
void add_eval_command(CLI::App& app, int& exit_code);  // eval broad
void add_allan_command(CLI::App& app, int& exit_code);
void add_study_command(CLI::App& app, int& exit_code);  // the reliability study and its report
void add_serve_command(CLI::App& app, int& exit_code);  // the live view in a browser
void add_emulate_command(CLI::App& app, int& exit_code, const char* argv0);

// Exit codes (sysexits.h spirit): 0 ok, 1 the check failed (a chip missing
// or wrong), 2 bad usage or input, 3 a bus or device error stopped the work.
inline constexpr int kExitOk = 0;
inline constexpr int kExitCheckFailed = 1;
inline constexpr int kExitUsage = 2;
inline constexpr int kExitDeviceError = 3;

// Prints "imulab COMMAND: <error>" on stderr; returns the exit code for it.
int report_failure(const char* command, const Error& error);

}  // namespace imulab::app
