// World Magnetic Model (WMM2025): the Earth's main magnetic field and its
// secular variation at a WGS84 position and date, as published by NOAA NCEI
// and BGS for NGA/DGC. Implemented from the formulas of the WMM technical
// report: a degree-12 spherical harmonic expansion with Schmidt
// semi-normalised associated Legendre functions, evaluated in geocentric
// spherical coordinates and rotated back to the local geodetic NED frame.
#pragma once

#include <array>
#include <optional>
#include <string>

#include "core/result.hpp"

namespace imulab::sim {

struct GeodeticPosition {
  double latitude_deg;   // geodetic, WGS84, [-90, 90]
  double longitude_deg;  // east positive
  double height_km;      // above the WGS84 ellipsoid (not above mean sea level)
};

struct MagneticField {
  double north_nT, east_nT, down_nT;             // X, Y, Z in the local geodetic NED frame
  double horizontal_nT, total_nT;                // H, F
  double declination_deg, inclination_deg;       // D (east positive), I (down positive)
  double d_north_nT_per_year, d_east_nT_per_year, d_down_nT_per_year; // secular variation
  double d_declination_deg_per_year, d_inclination_deg_per_year;
};

class WorldMagneticModel {
 public:
  static constexpr int kMaxDegree = 12;

  static const WorldMagneticModel& wmm2025();    // the embedded model
  double epoch_year() const { return epoch_year_; }               // 2025.0
  double valid_until_year() const { return epoch_year_ + 5.0; }   // 2030.0
  // Field at a position and decimal year. Returns an error (imulab::Result) when year is outside
  // [epoch, epoch+5] or latitude outside [-90, 90] or values are non-finite.
  // Height is not restricted (the model is specified for -1 km .. 850 km).
  // At the geographic poles X and Y are relative to the meridian of
  // `longitude_deg`. Where H == 0 the declination and its rate are
  // undefined and are returned as NaN.
  imulab::Result<MagneticField> field(const GeodeticPosition& where, double decimal_year) const;

 private:
  // Coefficients indexed [n][m], 0 <= m <= n <= kMaxDegree; nT and nT/year.
  using Table = std::array<std::array<double, kMaxDegree + 1>, kMaxDegree + 1>;

  WorldMagneticModel() = default;

  double epoch_year_ = 0.0;
  Table g_{}, h_{}, dg_{}, dh_{};
};

// Decimal year as the WMM software defines it: year + (day_of_year - 1) /
// days_in_year, so 2016-06-01 -> 2016 + 152/366 = 2016.4153 (leap year) and
// 2025-01-01 -> 2025.0. Month is clamped to 1..12; day is not checked.
double decimal_year(int year, int month, int day);

// imulab's --wmm LAT,LON[,HEIGHT_M[,YEAR]]: a place and date at which to
// take the declination from WMM2025. Latitude (geodetic, WGS84) in
// [-90, 90] and longitude (east positive) in [-180, 360] degrees, as the
// emulator's [site]; height above the ellipsoid in metres (default 0),
// within the model's specified -1 km .. 850 km; decimal year within
// WMM2025's validity 2025.0 .. 2030.0, or none (the caller takes its clock's
// "now": the parser reads no clock). Errors: one line naming --wmm, quoting
// the text and saying which field is wrong.
inline constexpr double kWmmMinHeight_m = -1000.0, kWmmMaxHeight_m = 850000.0;
struct WmmSite {
  double latitude_deg = 0.0, longitude_deg = 0.0, height_m = 0.0;
  std::optional<double> decimal_year;
};
imulab::Result<WmmSite> parse_wmm_site(const std::string& text);

}  // namespace imulab::sim
