// Import of "a plain CSV of x, y, z columns recorded elsewhere" (issue 4):
// e.g. ../shared/data/rawlogs/*.csv. Columns come from a header row (by
// name, or found automatically: x/y/z, *_x, *_x_raw, ...) or by number;
// the unit is given, and every value leaves in SI: µT for a magnetic
// field, m/s² for an acceleration.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "core/result.hpp"
#include "core/vec.hpp"

namespace imulab::calib {

enum class CsvUnit {
  Gauss,           // → µT (× 100)
  Microtesla,      // → µT
  CountsPerGauss,  // counts / gain (LSB per gauss) → µT; HMC5883L: 1090 LSB/Ga at ±1.3 Ga
  G,               // → m/s² (× 9.80665)
  Mps2,            // → m/s²
  CountsPerG,      // counts / gain (LSB per g) → m/s²; ADXL345 full resolution: 256 LSB/g
};
// "gauss" | "uT" | "counts-per-gauss" | "g" | "mps2" | "counts-per-g".
Result<CsvUnit> parse_csv_unit(const std::string& name);
bool is_magnetic(CsvUnit unit);
// `calibrate --columns X,Y,Z`: three different column numbers, counted from
// 1 (CsvImportOptions::columns), each at most INT_MAX. Errors: one line
// naming --columns, quoting the text and saying what is wrong.
Result<std::array<int, 3>> parse_csv_columns(const std::string& text);

struct CsvImportOptions {
  CsvUnit unit = CsvUnit::Microtesla;
  double gain = 0.0;  // LSB per gauss or per g: required for the counts units
  // Columns by number, 1-based (what a person counts in a spreadsheet).
  std::optional<std::array<int, 3>> columns;
  // Columns by header name (exact, case-insensitive).
  std::optional<std::array<std::string, 3>> column_names;
  // Time column by header name; by default one named t, t_s, time or time_s if present.
  std::optional<std::string> time_column;
  // A file without a time column sampled at a known rate (SisFall: 200 Hz):
  // row k (0-based, data rows only) gets t = k / rate. Ignored when the file
  // has a time column.
  std::optional<double> sample_rate_hz;
  char delimiter = ',';
  // Counts units only: a row with an axis at ±32767 counts (the end of an
  // int16, what a clipped chip logs) or at |full_scale_counts| (when above
  // 0: the declared range's end) is left out and counted (CsvData).
  bool exclude_saturated = true;
  double full_scale_counts = 0.0;
  // Stripped from the end of every line before it is split (SisFall ends
  // each row with ';'); 0: none.
  char line_terminator = 0;
};

// SisFall (Sucerquia et al., Sensors 17(1):198, 2017; its Readme.txt):
// ASCII, CRLF, no header, no time column, 200 Hz, nine integer columns a
// line, the last ending in ';':
//   1-3 ADXL345 x, y, z: 13 bits over ±16 g → 32/8192 g = 1/256 g per count
//   4-6 ITG3200 x, y, z: 16 bits over ±2000 °/s → 4000/65536 °/s per count
//       (the readme's formula; the datasheet's 1/14.375 °/s is 14 % larger)
//   7-9 MMA8451Q x, y, z: 14 bits over ±8 g → 16/16384 g = 1/1024 g per count
// Each chip's counts end at ±2^(bits−1): a count at or past 2^(bits−1) − 1 in
// magnitude is taken as clipped (full_scale_counts).
// The two accelerometers import (an accelerometer calibration's input); the
// gyroscope's columns have no consumer that takes a CSV (calibrate gyro needs
// the die temperature), its scale is stated here for whoever reads them.
enum class SisFallSensor { Adxl345, Mma8451q };
inline constexpr double kSisFallRate_hz = 200.0;
inline constexpr std::array<int, 3> kSisFallGyroColumns{4, 5, 6};
inline constexpr double kSisFallGyroLsbPerDps = 65536.0 / 4000.0;  // 16.384
// "adxl345" | "mma8451q".
Result<SisFallSensor> parse_sisfall_sensor(const std::string& name);
// One accelerometer's import options: its three columns, counts per g
// (256 or 1024), 200 Hz, the ';' terminator, its full scale (4095, 8191).
CsvImportOptions sisfall_options(SisFallSensor sensor);

struct CsvData {
  std::vector<Vec3> xyz;        // SI: µT or m/s²
  std::vector<double> t_s;      // empty when the file has no time column and no sample_rate_hz was given
  std::array<std::string, 3> column_names;  // as found (or "column N")
  bool magnetic = true;
  size_t skipped_lines = 0;     // blank and '#' comment lines
  size_t saturated_rows = 0;    // rows left out as clipped (see CsvImportOptions)
  size_t first_saturated_line = 0;  // 1-based line of the first, 0 when none
  std::vector<size_t> data_lines;   // the 1-based line of each row in xyz
};

// Whether the magnitudes fit the declared unit: the median |v| of an
// accelerometer at rest or turned slowly is ~1 g, of a magnetometer the
// Earth's 25-65 µT plus what the board adds. Refused outside 0.3-3 g or
// 5-500 µT, naming the unit the values look like (m/s² declared as g is
// 9.8 times too large; gauss declared as µT 100 times too small).
Status check_magnitudes(const CsvData& data, const std::string& source_name, const std::string& declared_unit);

// Errors (Parse, device = source name) name the line: "line 12: column 3
// ('mag_z_raw') is not a number: 'abc'".
Result<CsvData> parse_xyz_csv(const std::string& text, const std::string& source_name, const CsvImportOptions& options);
Result<CsvData> load_xyz_csv(const std::string& path, const CsvImportOptions& options);

}  // namespace imulab::calib
