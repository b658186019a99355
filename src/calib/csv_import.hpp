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
};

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
