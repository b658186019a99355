#include "calib/csv_import.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "core/number_list.hpp"
#include "core/units.hpp"

namespace imulab::calib {
namespace {

// |counts| at or beyond which a 16-bit reading is clipped: 32767 and -32768
// are the ends of an int16; -32767 is what most loggers write for the negative clip.
constexpr double kSaturatedCounts = 32767.0;

Error csv_error(const std::string& source, size_t line, const std::string& what) {
  Error e = make_error(ErrorKind::Parse, line ? "line " + std::to_string(line) + ": " + what : what);
  e.device = source;
  return e;
}

std::string trim(std::string s) {
  const auto not_space = [](unsigned char c) { return !std::isspace(c); };
  s.erase(s.begin(), std::find_if(s.begin(), s.end(), not_space));
  s.erase(std::find_if(s.rbegin(), s.rend(), not_space).base(), s.end());
  if (s.size() >= 2 && s.front() == '"' && s.back() == '"') s = s.substr(1, s.size() - 2);
  return s;
}

std::string lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::vector<std::string> split(const std::string& line, char delimiter) {
  std::vector<std::string> out;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, delimiter)) out.push_back(trim(field));
  if (!line.empty() && line.back() == delimiter) out.emplace_back();
  return out;
}

std::optional<double> to_number(const std::string& s) {
  if (s.empty()) return std::nullopt;
  double v = 0;
  const char* begin = s.data() + (s[0] == '+' ? 1 : 0);
  auto [end, ec] = std::from_chars(begin, s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

// A header name for axis 'x': "x", "mag_x", "x_raw", "mag_x_raw", "accel x".
bool names_axis(const std::string& name, char axis) {
  const std::string n = lower(name);
  std::vector<std::string> parts;
  std::string part;
  for (char c : n) {
    if (c == '_' || c == ' ' || c == '-' || c == '.') {
      parts.push_back(part);
      part.clear();
    } else {
      part += c;
    }
  }
  parts.push_back(part);
  return std::count(parts.begin(), parts.end(), std::string(1, axis)) == 1;
}

}  // namespace

Result<CsvUnit> parse_csv_unit(const std::string& name) {
  const std::string n = lower(name);
  if (n == "gauss" || n == "ga" || n == "g-field") return CsvUnit::Gauss;
  if (n == "ut" || n == "microtesla" || n == "µt") return CsvUnit::Microtesla;
  if (n == "counts-per-gauss") return CsvUnit::CountsPerGauss;
  if (n == "g") return CsvUnit::G;
  if (n == "mps2" || n == "m/s2" || n == "m/s²") return CsvUnit::Mps2;
  if (n == "counts-per-g") return CsvUnit::CountsPerG;
  return make_error(ErrorKind::InvalidArgument, "unknown unit '" + name +
                                                    "' (gauss, uT, counts-per-gauss, g, mps2, counts-per-g)");
}

Result<std::array<int, 3>> parse_csv_columns(const std::string& text) {
  const auto bad = [&text](const std::string& why) {
    return make_error(ErrorKind::InvalidArgument, "--columns '" + text + "' " + why);
  };
  const auto f = split_fields(text);
  std::array<int, 3> cols{};
  bool ok = f.size() == 3;
  for (size_t i = 0; ok && i < 3; ++i) {
    const auto v = parse_integer(f[i]);
    ok = v && *v >= 1 && *v <= std::numeric_limits<int>::max();
    if (ok) cols[i] = static_cast<int>(*v);
  }
  if (!ok) return bad("must be X,Y,Z column numbers, counted from 1, e.g. 2,3,4");
  for (size_t i = 0; i < 3; ++i)
    for (size_t j = i + 1; j < 3; ++j)
      if (cols[i] == cols[j])
        return bad("names column " + std::to_string(cols[i]) + " for two axes (" + "xyz"[i] + " and " + "xyz"[j] + ")");
  return cols;
}

bool is_magnetic(CsvUnit unit) {
  return unit == CsvUnit::Gauss || unit == CsvUnit::Microtesla || unit == CsvUnit::CountsPerGauss;
}

Result<CsvData> parse_xyz_csv(const std::string& text, const std::string& src, const CsvImportOptions& o) {
  const bool counts = o.unit == CsvUnit::CountsPerGauss || o.unit == CsvUnit::CountsPerG;
  if (counts && !(std::isfinite(o.gain) && o.gain > 0)) {
    return csv_error(src, 0, "counts need a gain (LSB per gauss or per g) above zero");
  }
  if (o.sample_rate_hz && !(std::isfinite(*o.sample_rate_hz) && *o.sample_rate_hz > 0)) {
    return csv_error(src, 0, "the sample rate must be above 0 Hz");
  }
  double factor = 1.0;  // input unit -> SI
  switch (o.unit) {
    case CsvUnit::Gauss: factor = units::kMicroteslaPerGauss; break;
    case CsvUnit::Microtesla: factor = 1.0; break;
    case CsvUnit::CountsPerGauss: factor = units::kMicroteslaPerGauss / o.gain; break;
    case CsvUnit::G: factor = units::kStandardGravity_mps2; break;
    case CsvUnit::Mps2: factor = 1.0; break;
    case CsvUnit::CountsPerG: factor = units::kStandardGravity_mps2 / o.gain; break;
  }

  CsvData out;
  out.magnetic = is_magnetic(o.unit);
  std::istringstream in(text);
  std::string line;
  size_t line_no = 0;
  bool first = true;
  std::array<int, 3> col{};  // 0-based
  int time_col = -1;
  size_t width = 0;
  size_t last_data_line = 0;
  size_t row_count = 0;  // data rows read, clipped ones included
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (o.line_terminator) {
      while (!line.empty() && std::isspace(static_cast<unsigned char>(line.back()))) line.pop_back();
      if (!line.empty() && line.back() == o.line_terminator) line.pop_back();
    }
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') {
      ++out.skipped_lines;
      continue;
    }
    auto fields = split(line, o.delimiter);
    if (first) {
      first = false;
      width = fields.size();
      // A header names columns: some field is not a number. With the columns
      // given by number only those three decide, so a data row whose other
      // fields are text (SisFall ends each row with "70;") is not taken for one.
      const auto not_number = [](const std::string& f) { return !to_number(f); };
      bool header = std::any_of(fields.begin(), fields.end(), not_number);
      if (header && o.columns && !o.time_column) {
        header = false;
        for (int c : *o.columns)
          if (c >= 1 && c <= static_cast<int>(fields.size()) && not_number(fields[static_cast<size_t>(c - 1)])) header = true;
      }
      if (header) {
        auto find = [&](const std::string& name) -> int {
          for (size_t i = 0; i < fields.size(); ++i)
            if (lower(fields[i]) == lower(name)) return static_cast<int>(i);
          return -1;
        };
        if (o.columns) {
          for (int a = 0; a < 3; ++a) col[a] = (*o.columns)[a] - 1;
        } else if (o.column_names) {
          for (int a = 0; a < 3; ++a) {
            col[a] = find((*o.column_names)[a]);
            if (col[a] < 0) return csv_error(src, line_no, "no column named '" + (*o.column_names)[a] + "' in the header");
          }
        } else {
          for (int a = 0; a < 3; ++a) {
            const char axis = "xyz"[a];
            std::vector<int> hits;
            for (size_t i = 0; i < fields.size(); ++i)
              if (names_axis(fields[i], axis)) hits.push_back(static_cast<int>(i));
            if (hits.size() != 1) {
              return csv_error(src, line_no,
                               std::to_string(hits.size()) + " header columns name axis " + std::string(1, axis) +
                                   ": give the columns by name or number");
            }
            col[a] = hits[0];
          }
        }
        if (o.time_column) {
          time_col = find(*o.time_column);
          if (time_col < 0) return csv_error(src, line_no, "no time column named '" + *o.time_column + "'");
        } else {
          for (const char* name : {"t", "t_s", "time", "time_s"})
            if (time_col < 0) time_col = find(name);
        }
        for (int a = 0; a < 3; ++a) {
          if (col[a] < 0 || col[a] >= static_cast<int>(fields.size())) {
            return csv_error(src, line_no, "column " + std::to_string(col[a] + 1) + " is not in the header's " +
                                               std::to_string(fields.size()) + " columns");
          }
          out.column_names[a] = fields[static_cast<size_t>(col[a])];
        }
        continue;
      }
      // No header: columns by number, or the only three there are.
      if (o.column_names || o.time_column) {
        return csv_error(src, line_no, "columns were named, but the file has no header row");
      }
      if (o.columns) {
        for (int a = 0; a < 3; ++a) col[a] = (*o.columns)[a] - 1;
      } else if (fields.size() == 3) {
        col = {0, 1, 2};
      } else {
        return csv_error(src, line_no, "no header and " + std::to_string(fields.size()) +
                                           " columns: give the x, y, z column numbers");
      }
      for (int a = 0; a < 3; ++a) {
        if (col[a] < 0 || col[a] >= static_cast<int>(fields.size())) {
          return csv_error(src, line_no, "column " + std::to_string(col[a] + 1) + " is not in the line's " +
                                             std::to_string(fields.size()) + " columns");
        }
        out.column_names[a] = "column " + std::to_string(col[a] + 1);
      }
    }
    if (fields.size() != width) {
      return csv_error(src, line_no, std::to_string(fields.size()) + " fields, the first row has " +
                                         std::to_string(width));
    }
    Vec3 v;
    std::array<double, 3> raw{};  // as written in the file
    for (int a = 0; a < 3; ++a) {
      const std::string& f = fields[static_cast<size_t>(col[a])];
      const auto x = to_number(f);
      if (!x) {
        return csv_error(src, line_no, "column " + std::to_string(col[a] + 1) + " ('" + out.column_names[a] +
                                           "') is not a number: '" + f + "'");
      }
      raw[a] = *x;
      v[a] = *x * factor;
    }
    if (time_col >= 0) {
      const auto tv = to_number(fields[static_cast<size_t>(time_col)]);
      if (!tv) return csv_error(src, line_no, "the time column is not a number: '" + fields[static_cast<size_t>(time_col)] + "'");
      // Rest detection and the fits take the rows in order: time going back
      // or standing still is a broken or edited file, refused.
      if (!out.t_s.empty() && *tv <= out.t_s.back()) {
        std::ostringstream m;
        m.precision(9);
        m << "time " << *tv << " s " << (*tv < out.t_s.back() ? "is before" : "is the same time as")
          << " the previous row's " << out.t_s.back() << " s (line " << last_data_line << "): time stamps "
          << (*tv < out.t_s.back() ? "out of order" : "duplicated");
        return csv_error(src, line_no, m.str());
      }
    }
    // A count at the end of the 16-bit range is a clipped reading (a real
    // log's ±32767 of a saturated gyro or accelerometer), not the quantity:
    // the row is left out (a fit through it would be pulled towards the
    // clip) and counted.
    const size_t data_rows = row_count++;
    if (counts && o.exclude_saturated) {
      bool clipped = false;
      for (int a = 0; a < 3; ++a) {
        clipped = clipped || std::abs(raw[a]) >= kSaturatedCounts ||
                  (o.full_scale_counts > 0 && std::abs(raw[a]) >= o.full_scale_counts);
      }
      if (clipped) {
        if (out.saturated_rows++ == 0) out.first_saturated_line = line_no;
        continue;
      }
    }
    if (time_col >= 0) out.t_s.push_back(*to_number(fields[static_cast<size_t>(time_col)]));
    // By the rate, a row keeps its place in time when clipped rows before it are left out.
    else if (o.sample_rate_hz) out.t_s.push_back(static_cast<double>(data_rows) / *o.sample_rate_hz);
    out.data_lines.push_back(line_no);
    last_data_line = line_no;
    out.xyz.push_back(v);
  }
  if (out.xyz.empty())
    return csv_error(src, 0, out.saturated_rows ? "every data row is saturated (at the end of the count range)" : "no data rows");
  return out;
}

Result<SisFallSensor> parse_sisfall_sensor(const std::string& name) {
  const std::string n = lower(name);
  if (n == "adxl345") return SisFallSensor::Adxl345;
  if (n == "mma8451q") return SisFallSensor::Mma8451q;
  return make_error(ErrorKind::InvalidArgument, "unknown SisFall sensor '" + name + "' (adxl345, mma8451q)");
}

CsvImportOptions sisfall_options(SisFallSensor sensor) {
  CsvImportOptions o;
  o.delimiter = ',';
  o.line_terminator = ';';
  o.sample_rate_hz = kSisFallRate_hz;
  o.unit = CsvUnit::CountsPerG;
  switch (sensor) {
    case SisFallSensor::Adxl345:
      o.columns = std::array<int, 3>{1, 2, 3};
      o.gain = 8192.0 / 32.0;  // 13 bits over 32 g
      o.full_scale_counts = 4095.0;
      break;
    case SisFallSensor::Mma8451q:
      o.columns = std::array<int, 3>{7, 8, 9};
      o.gain = 16384.0 / 16.0;  // 14 bits over 16 g
      o.full_scale_counts = 8191.0;
      break;
  }
  return o;
}

Status check_magnitudes(const CsvData& d, const std::string& src, const std::string& declared) {
  if (d.xyz.empty()) return {};
  std::vector<double> norms;
  norms.reserve(d.xyz.size());
  for (const auto& v : d.xyz) norms.push_back(v.norm());
  std::nth_element(norms.begin(), norms.begin() + static_cast<std::ptrdiff_t>(norms.size() / 2), norms.end());
  const double median = norms[norms.size() / 2];
  const double g = units::kStandardGravity_mps2;
  const double lo = d.magnetic ? 5.0 : 0.3 * g, hi = d.magnetic ? 500.0 : 3.0 * g;
  if (median >= lo && median <= hi) return {};
  std::ostringstream m;
  m.precision(4);
  if (d.magnetic) {
    m << "the median |field| is " << median << " uT with --unit " << declared << ", outside " << lo << "-" << hi
      << " uT (the Earth's is 25-65)";
    if (median < lo && median * units::kMicroteslaPerGauss >= lo) m << ": the values look like gauss (--unit gauss)";
    else if (median > hi && median / units::kMicroteslaPerGauss <= hi) m << ": the values look like uT (--unit uT)";
    else m << ": check --unit and --gain";
  } else {
    m << "the median |acceleration| is " << median / g << " g with --unit " << declared << ", outside 0.3-3 g";
    if (median > hi && median / g >= lo && median / g <= hi) m << ": the values look like m/s² (--unit mps2)";
    else if (median < lo && median * g >= lo) m << ": the values look like g (--unit g)";
    else m << ": check --unit and --gain";
  }
  Error e = make_error(ErrorKind::InvalidArgument, m.str());
  e.device = src;
  return e;
}

Result<CsvData> load_xyz_csv(const std::string& path, const CsvImportOptions& options) {
  std::ifstream in(path);
  if (!in) {
    Error e = make_error(ErrorKind::Io, "cannot open the CSV file", errno);
    e.device = path;
    return e;
  }
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_xyz_csv(ss.str(), path, options);
}

}  // namespace imulab::calib
