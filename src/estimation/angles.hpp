// Angles from one sample: the thesis's formulas exactly (SPEC §1), and the
// product's (SPEC §4.6): aerospace roll/pitch by atan2, tilt-compensated
// heading, declination from the WMM.
//
// Frames and units. Every vector is in the BOARD frame of the Sensor Stick:
// x forward, y LEFT, z up out of the board (a flat board reads +1 g on z).
// Accelerations are specific force in any one unit (the formulas use ratios
// only), fields in any one unit; angles are in degrees, named `_deg`.
//
// Every function checks its input: a non-finite component, a zero vector or
// a geometry that leaves the angle undefined returns an Error of kind
// InvalidArgument naming what was wrong, never a NaN.
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "core/result.hpp"
#include "core/vec.hpp"

namespace imulab::estimation {

// ---------------------------------------------------------------- ranges --

// The two output ranges of the thesis's rutinaAcel (§3.2: "en un rango de
// 0-360° o de -180-+180°"), half-open: [0, 360) and [-180, 180).
enum class AngleRange { ZeroTo360, PlusMinus180 };

Result<double> wrap_deg(double angle_deg, AngleRange range);

// rutinaIntervalos (§3.2: "se manipulan los valores de los ángulos para
// obtener una resolución de 5° o 10°"). The thesis's text does not say how;
// its C code (Annex 1) is not part of the text we have. `Nearest` is the
// default because the only rounding whose code the thesis prints, the
// gyroscope's (§6.3, `*anguloTotalX = round(*anguloTotalX)`), rounds to the
// nearest; `Floor` (truncation in 0..360) is the other reading. Any step > 0
// is accepted; the thesis used 5 and 10.
enum class QuantiseMode { Nearest, Floor };
Result<double> quantise_deg(double angle_deg, double step_deg, QuantiseMode mode = QuantiseMode::Nearest);

// --------------------------------------------------- accelerometer units --

// counts / sensitivity → g (rutinaAcel: "dividida por la sensibilidad del
// sensor"); lsb_per_g is the range's (ADXL345 10-bit: 256, 128, 64, 32).
Result<Vec3> counts_to_g(const std::array<int16_t, 3>& counts, double lsb_per_g);
// g → m/s² (× 9.80665, SPEC §1).
Vec3 g_to_mps2(const Vec3& a_g);

// ------------------------------------------------------ thesis's tilt ------

// The thesis's two angles: "angle of the X axis" (rotation about board x:
// in this frame the roll, right side down positive) and "angle of the Y
// axis" (rotation about board y: the pitch, nose up positive) for a tilt
// about one axis at a time.
struct ThesisTilt {
  double angle_x_deg = 0.0;
  double angle_y_deg = 0.0;
};

// How an atan-based angle is extended to a full turn. The thesis says only
// that the angles were "manipulated" into 0..360 or -180..180 (§3.2) and
// shows a full 360° turn on each axis (§6.1, Figures 18-19); atan alone
// repeats every 180° (two-axis) or folds at ±90° (three-axis), so a full
// turn needs the one sign atan throws away: that of a_z (board upside down
// or not). This is our reconstruction, documented as such:
//   two-axis:   a_z < 0 → angle + 180°   (= atan2(num, a_z), same angle)
//   three-axis: a_z < 0 → 180° − angle   (the fold at ±90° undone)
// then wrap_deg into the range asked for. For a turn about x alone both give
// the turn angle itself over 0..360.
enum class AtanExtension {
  None,             // the printed formula: atan, -90..90
  FullTurnFromSignOfZ,
};

// Thesis §5.2: angle_x = atan(a_y / a_z), angle_y = atan(a_x / a_z).
// a_z = 0 gives ±90° (what C's atan(±inf) gives); an angle whose numerator
// and denominator are both zero is undefined → Error.
Result<ThesisTilt> tilt_two_axis_deg(const Vec3& accel, AtanExtension ext = AtanExtension::None);
// Thesis §5.2: angle_x = atan(a_y / sqrt(a_x² + a_z²)),
//              angle_y = atan(a_x / sqrt(a_y² + a_z²)).
// Defined for every non-zero vector (zero numerator and denominator only at
// a = 0 or, for one angle, a along the other axis exactly → Error).
Result<ThesisTilt> tilt_three_axis_deg(const Vec3& accel, AtanExtension ext = AtanExtension::None);

// The whole of the thesis's per-period accelerometer angle computation
// after the filter: formula → full-turn extension → range → quantisation
// (rutinaIntervalos) → range again (358° quantised to 360° is 0°).
enum class ThesisTiltFormula { TwoAxis, ThreeAxis };
struct ThesisTiltOptions {
  ThesisTiltFormula formula = ThesisTiltFormula::ThreeAxis;
  AtanExtension extension = AtanExtension::FullTurnFromSignOfZ;
  AngleRange range = AngleRange::ZeroTo360;
  double quantise_step_deg = 0.0;  // 0: off; the thesis used 5 or 10
  QuantiseMode quantise_mode = QuantiseMode::Nearest;
};
Result<ThesisTilt> thesis_tilt_deg(const Vec3& accel, const ThesisTiltOptions& options = {});

// ------------------------------------------------ aerospace roll, pitch ----

// Aerospace Z-Y-X angles of the board (as sim::attitude_from_euler_deg):
// roll (right side down positive, [-180, 180)), pitch (nose up positive, [-90, 90]).
// Derivation for x fwd, y left, z up: the board→ENU rotation is
// Rz(yaw)·Ry(−pitch)·Rx(roll), so gravity's reaction (0, 0, g) seen in the
// board frame is Rx(−roll)·Ry(pitch)·(0, 0, g)
//   = g (sin pitch, cos pitch · sin roll, cos pitch · cos roll), hence
//   roll = atan2(a_y, a_z),  pitch = atan2(a_x, sqrt(a_y² + a_z²)).
// Near pitch ±90° (a along x) a_y and a_z carry no roll information: when
// sqrt(a_y² + a_z²) < |a|·sin(singular_band_deg), `roll_defined` is false
// and roll is `held_roll_deg` (the caller's previous roll, or 0).
struct RollPitchParams {
  double singular_band_deg = 1.0;  // within this of pitch ±90° roll is undefined
};
struct RollPitch {
  double roll_deg = 0.0;
  double pitch_deg = 0.0;
  bool roll_defined = true;
};
Result<RollPitch> roll_pitch_deg(const Vec3& accel, const RollPitchParams& params = {}, double held_roll_deg = 0.0);

// The same three angles from an orientation (a fusion filter's board → ENU
// quaternion), the inverse of sim::attitude_from_euler_deg: with R the
// rotation matrix of Rz(90° − heading)·Ry(−pitch)·Rx(roll), its bottom row
// is (sin pitch, cos pitch · sin roll, cos pitch · cos roll) and its first
// column (cos pitch · cos yaw, cos pitch · sin yaw, ·). Heading is of board
// x clockwise from the frame's north (magnetic for a filter's frame: add the
// declination), in [0, 360). At pitch ±90° roll and heading share one axis:
// roll is then 0 and the heading carries the turn. A quaternion with a
// non-finite component or of zero norm (a diverged filter) → Error.
struct EulerDeg {
  double roll_deg = 0.0;
  double pitch_deg = 0.0;
  double heading_deg = 0.0;
};
Result<EulerDeg> euler_from_attitude_deg(const Quat& board_to_enu);

// ------------------------------------------------------------- heading -----

// Level heading (rutinaMagne): atan2(B_y, B_x) + declination_deg, i.e. the
// heading of the board's x axis clockwise from TRUE north when the
// declination (east positive) is given, from magnetic north when it is 0.
//
// Why atan2(B_y, B_x) is clockwise here although atan2 is counter-clockwise:
// the horizontal field points to magnetic north. Turning the board's nose
// clockwise (seen from above) by h from magnetic north puts north at h
// counter-clockwise from x, i.e. towards +y, because y points LEFT (x fwd,
// y left, z up is right-handed with z up). So the field reads
// (H cos h, H sin h) in (x, y), and atan2(B_y, B_x) = h. (In an x fwd,
// y RIGHT frame the same heading would be atan2(−B_y, B_x).) Checked against
// the emulator in tests/sim/test_stick_truth.cpp and tests/estimation.
Result<double> heading_deg(const Vec3& field, double declination_deg = 0.0, AngleRange range = AngleRange::ZeroTo360);

// Tilt-compensated heading (SPEC §4.6): the field is turned back to the
// level frame by the roll and pitch, b_level = Ry(−pitch)·Rx(roll)·b:
//   X_h = B_x cos p − sin p (B_y sin r + B_z cos r)
//   Y_h = B_y cos r − B_z sin r
// and heading = atan2(Y_h, X_h) + declination (same clockwise argument as
// above). A field with no horizontal part in the level frame → Error.
Result<double> tilt_compensated_heading_deg(const Vec3& field, double roll_deg, double pitch_deg,
                                            double declination_deg = 0.0, AngleRange range = AngleRange::ZeroTo360);
// The same with roll and pitch from the accelerometer (roll_pitch_deg). Near
// pitch ±90° roll is undefined and taken as 0, so the heading is then the
// yaw for roll 0 (roll and yaw are one rotation there).
Result<double> tilt_compensated_heading_deg(const Vec3& field, const Vec3& accel, double declination_deg = 0.0,
                                            AngleRange range = AngleRange::ZeroTo360,
                                            const RollPitchParams& params = {});

// rutinaAngulo (§5.2): angle turned = heading now − heading at start, wrapped.
Result<double> rotated_angle_deg(double heading_now_deg, double heading_start_deg,
                                 AngleRange range = AngleRange::PlusMinus180);

// ---------------------------------------------------------- declination -----

// The thesis's value for Teruel in 2016 (§4: 0°14' W), west negative. A
// given constant: 2016 is outside WMM2025's validity (2025.0–2030.0).
inline constexpr double kTeruel2016Declination_deg = -(14.0 / 60.0);

// Declination (east positive, degrees) from WMM2025 at a WGS84 position and
// decimal year; Error outside 2025.0–2030.0, at a bad position, or where the
// horizontal field vanishes (declination undefined).
Result<double> wmm_declination_deg(double latitude_deg, double longitude_deg, double height_km, double decimal_year);

// --------------------------------------------------- iron correction -------

// Hard/soft-iron correction as plain parameters (the fits are in src/calib):
// calibrated = soft_iron · (raw − hard_iron), field units throughout.
struct IronCorrection {
  Vec3 hard_iron = Vec3::Zero();
  Mat3 soft_iron = Mat3::Identity();
};
Result<Vec3> apply_iron_correction(const Vec3& raw, const IronCorrection& correction);
// The thesis's (α, β, σ) (Tables 5, 6) as an IronCorrection: hard iron
// (α, β, 0); σ = radius X / radius Y as a diagonal soft-iron matrix that
// shrinks the longer axis to the shorter one: σ ≥ 1 divides X by σ (§4:
// "se dividirán los valores de X por este valor"), σ < 1 multiplies Y by σ
// ("se haría la operación inversa"), so both radii become min(rX, rY).
Result<IronCorrection> thesis_iron_correction(double alpha, double beta, double sigma);

}  // namespace imulab::estimation
