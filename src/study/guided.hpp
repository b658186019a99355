// The guided study (issue 6: "on hardware, the same command guides the
// person through each step ..., detects rest and transitions itself, and can
// resume a study interrupted part-way"). Each experiment's plan (plan.hpp) is
// cut into steps a person can follow; each step is prompted, started with
// Enter, acquired on the live stick (hardware, or an emulated stick moved by
// an emulated operator), and its still hold found by rest detection
// (calib::LiveRestDetector) rather than by the clock. Every step is its own
// crash-safe recording, taken as it arrives; once all of an experiment's
// steps are in, they are joined into DIR/recordings/<experiment>.imrec with
// the windows re-timed to where they were found, the file `study --from`
// and the analyses read.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "bus/i2c_bus.hpp"
#include "core/result.hpp"
#include "core/time.hpp"
#include "study/plan.hpp"
#include "study/study.hpp"

namespace imulab::study {

// One step a person does: the plan's segment (from, to] (plan time), the
// windows inside it, and — when the step ends in a still window — that
// window, whose start is found by rest detection.
struct GuidedStep {
  size_t index = 0;  // 0-based, within its experiment
  Nanos from{0}, to{0};
  std::vector<size_t> windows;  // indices into plan.windows
  std::optional<size_t> hold;   // the still window the step ends in
  std::string instructions;     // what to do, for the prompt
};

// The plan cut at window ends no window straddles; a trailing segment
// without windows is not a step (nothing is measured in it).
std::vector<GuidedStep> guided_steps(const Plan& plan);

enum class Answer { Enter, Stop, EndOfInput };

struct GuidedIo {
  // Shows the prompt and waits for Enter (or a stop, or the end of input).
  std::function<Answer(const std::string& prompt)> wait_enter;
  std::function<void(const std::string& line)> say;
  std::function<bool()> stop_requested;  // Ctrl-C
};

struct GuidedOptions {
  StudyOptions study;                     // out, seed, quick, config (emulator), only
  bus::I2cBus* hardware_bus = nullptr;    // hardware; null: the emulator with the emulated operator
  Clock* hardware_clock = nullptr;
  // Emulated operator: on this step (1-based, counted over the whole run's
  // prompts of the experiment) the first attempt is never still, so the step
  // is asked again (tests of the reason given). 0: never.
  int sim_shake_step = 0;
};

// Rest detection in a step: 2 s still after 2 s still (LiveRestDetector),
// found within the step's nominal time × 1.5 + 30 s of Enter, or the step is
// asked again.
inline constexpr double kGuidedRestHold_s = 2.0;
inline constexpr double kGuidedRestSlack_s = 30.0;

// The identity every recording of a study carries (header extra
// "study_identity"): what produced it — emulator or board, seed, quick,
// configuration — so that a DIR of another study is refused, not mixed.
inline constexpr const char* kIdentityKey = "study_identity";
inline constexpr const char* kGuidedKey = "study_guided";
std::string emulator_identity(const StudyOptions& o, bool guided);

// Refuses (one line) when a recording or step in DIR/recordings carries
// another identity than `identity`.
Status check_identity(const std::filesystem::path& out, const std::string& identity);

// What a guided run found in DIR and did (for the command's report).
struct GuidedSummary {
  std::vector<std::string> resumed;  // "mag: 12 of 37 steps kept, resuming at step 13"
  std::vector<std::string> kept;     // experiments whose joined recording was complete
  int prompts = 0;
};

// Runs (or resumes) the guided study and then the analyses (run_study on
// the joined recordings). A stop (Ctrl-C, end of input) is an error whose
// message says what is recorded and how to resume; is_guided_stop tells it.
Result<StudyResult> run_guided_study(const GuidedOptions& options, const GuidedIo& io, GuidedSummary& summary,
                                     const StudyProgress& progress = {});
bool is_guided_stop(const Error& e);

}  // namespace imulab::study
