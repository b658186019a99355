// The emulated SparkFun 9DOF Sensor Stick: an EmulatedBus with the three
// chip emulators on it, fed by a physics model (motion, gravity, the Earth's
// field from WMM2025, per-sensor error models). Everything random is seeded
// from StickConfig::seed; time comes from the injected clock.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "bus/emulated_bus.hpp"
#include "core/result.hpp"
#include "core/time.hpp"
#include "sim/physics.hpp"

namespace imulab::sim {

enum class MagnetometerPart { Hmc5883l, Qmc5883l };

// The knobs on the error models that a config file or flag can turn.
struct ErrorSettings {
  bool ideal = false;                    // perfect sensors: no bias, scale, noise, iron
  double accel_noise_scale = 1.0;        // multiplies the default noise densities
  double mag_noise_scale = 1.0;
  double gyro_noise_scale = 1.0;
  std::optional<Vec3> hard_iron_uT;      // instead of the thesis's Table 5 values
  double vibration_mps2 = 0.0;           // σ of table vibration
  std::optional<Vec3> gyro_bias_dps;     // fixed turn-on bias instead of a random draw
  // The ADXL345 turned on the board by this rotation vector (degrees, each
  // within ±10: a chip soldered askew): a vector v reads R(θ)ᵀ v in its
  // axes. Default none (chip axes = board axes). Only a 12-parameter fit
  // with known attitudes can see it (src/calib/README.md).
  std::optional<Vec3> accel_mounting_deg;
};

struct StickConfig {
  uint64_t seed = 1;
  // Board attitude (static), aerospace Z-Y-X Euler angles in degrees:
  // yaw = heading of the board's X axis from true north (clockwise),
  // pitch = nose (X) up positive, roll = right wing (Y) down positive.
  double roll_deg = 0.0, pitch_deg = 0.0, yaw_deg = 0.0;

  bool accel_present = true;
  bool mag_present = true;
  bool gyro_present = true;
  MagnetometerPart magnetometer = MagnetometerPart::Hmc5883l;  // the clone answers at 0x0D
  uint16_t accel_address = 0x53;  // 0x1D with ALT ADDRESS high
  uint16_t gyro_address = 0x68;   // 0x69 with AD0 high

  Site site;                      // where and when (gravity, Earth field)
  ErrorSettings errors;           // adjustments to the datasheet-based error models
};

// The error models a config asks for: the defaults, adjusted.
ErrorModels resolve_error_models(const ErrorSettings& settings);

// Reads a small TOML file (see docs in README "Emulator configuration"):
// every key optional, unknown keys are an error naming the key and line.
Result<StickConfig> parse_stick_config(const std::string& toml_text, const std::string& source_name);
Result<StickConfig> load_stick_config(const std::string& path);
// "hmc5883l" | "qmc5883l" | "none" (empty optional = no magnetometer).
Result<std::optional<MagnetometerPart>> parse_magnetometer_choice(const std::string& name);
// Command-line specs of the emulated stick (imulab's --attitude and --turn).
// Errors are one line naming the option, quoting the text and saying what is
// wrong; the ranges are the configuration file's (roll_deg .. heading_deg).
//
// --attitude ROLL,PITCH,HEADING in degrees, StickConfig's Z-Y-X angles:
// roll in [-180, 180], pitch in [-90, 90], heading in [-360, 360].
struct Attitude {
  double roll_deg = 0.0, pitch_deg = 0.0, heading_deg = 0.0;
};
Result<Attitude> parse_attitude(const std::string& text);

// --turn AXIS,DPS[,START_S]: a turntable under the board (ConstantRotation)
// about board x, y or z (either case) at DPS °/s, within the ITG-3200's
// ±2000 °/s full scale (PS-ITG-3200A §3.1: beyond it the emulated gyro
// clips), from START_S s of the stick's clock (default 0, at most
// kMaxTurnStart_s so that it fits the clock's int64 nanoseconds).
inline constexpr double kMaxTurnRate_dps = 2000.0;
inline constexpr double kMaxTurnStart_s = 1e8;  // about 3 years
struct Turn {
  char axis = 'z';                 // 'x' | 'y' | 'z'
  Vec3 board_axis = Vec3::UnitZ();
  double rate_dps = 0.0;
  double start_s = 0.0;
};
Result<Turn> parse_turn(const std::string& text);

// The same config as TOML text: seed, attitude, chips and site round-trip
// through parse_stick_config.
std::string to_toml(const StickConfig& config);

class EmulatedStick {
 public:
  // `models` replaces resolve_error_models(config.errors) when given.
  EmulatedStick(const StickConfig& config, Clock& clock, std::optional<ErrorModels> models = std::nullopt);
  ~EmulatedStick();
  bus::EmulatedBus& bus() { return bus_; }
  const StickConfig& config() const { return config_; }
  Physics& physics() { return *physics_; }

 private:
  StickConfig config_;
  bus::EmulatedBus bus_;
  std::shared_ptr<Physics> physics_;
};

}  // namespace imulab::sim
