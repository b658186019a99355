// WMM2025 evaluation, written from the equations of the WMM technical
// report (NOAA NCEI / BGS, "The US/UK World Magnetic Model for 2025-2030").
//
//  1. Geodetic (phi, lambda, h) on WGS84 -> geocentric spherical (phi', lambda, r).
//  2. Gauss coefficients at time t: g(t) = g(t0) + (t - t0) * dg/dt (same for h).
//  3. Field in geocentric spherical components, reference radius a = 6371.2 km:
//       X' = -sum_n (a/r)^(n+2) sum_m (g cos m.lambda + h sin m.lambda) dP_n^m(sin phi')/dphi'
//       Y' = 1/cos phi' sum_n (a/r)^(n+2) sum_m m (g sin m.lambda - h cos m.lambda) P_n^m(sin phi')
//       Z' = -sum_n (n+1) (a/r)^(n+2) sum_m (g cos m.lambda + h sin m.lambda) P_n^m(sin phi')
//     with P_n^m the Schmidt semi-normalised associated Legendre functions.
//     The secular variation is the same sums with dg/dt, dh/dt.
//  4. Rotation by (phi' - phi) back to the geodetic NED frame.
//
// Pole handling: the report evaluates Y' at the geographic poles with a
// separate recursion because 1/cos phi' diverges there. Here the same limit
// is built in everywhere: every P_n^m with m >= 1 carries a factor
// sin(theta) = cos(phi'), so we run the Legendre recursion directly on
// Q_n^m = P_n^m / sin(theta) (the recursion in n is linear for fixed m, so
// Q obeys it too, started from Q_m^m = P_m^m / sin(theta)). Y' then needs
// no division and is exact at the poles and smooth next to them.
#include "sim/wmm/wmm.hpp"

#include "core/number_list.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <string>

namespace imulab::sim {
namespace {

struct CoefficientRow {
  int n, m;
  double g, h, dg, dh;
};

constexpr CoefficientRow kWmm2025Rows[] = {
#include "wmm2025_coefficients.inc"
};
constexpr double kWmm2025Epoch = 2025.0;

constexpr double kReferenceRadius_km = 6371.2;             // WMM geomagnetic reference radius
constexpr double kWgs84SemiMajor_km = 6378.137;            // WGS84 a
constexpr double kWgs84Flattening = 1.0 / 298.257223563;   // WGS84 f
constexpr double kWgs84Ecc2 = kWgs84Flattening * (2.0 - kWgs84Flattening);  // e^2
constexpr double kRadPerDeg = std::numbers::pi / 180.0;
constexpr double kDegPerRad = 180.0 / std::numbers::pi;

constexpr int N = WorldMagneticModel::kMaxDegree;
using Grid = std::array<std::array<double, N + 1>, N + 1>;

// Schmidt semi-normalised P_n^m(cos theta), dP_n^m/dtheta and, for m >= 1,
// Q_n^m = P_n^m / sin theta, for theta the geocentric colatitude.
//   diagonal:  P_1^1 = s,  P_n^n = sqrt((2n-1)/(2n)) s P_{n-1}^{n-1}  (n >= 2)
//   column:    P_n^m = ((2n-1) c P_{n-1}^m - sqrt((n-1)^2 - m^2) P_{n-2}^m) / sqrt(n^2 - m^2)
// with c = cos theta, s = sin theta; derivatives by differentiating these.
struct Legendre {
  Grid p{}, dp{}, q{};

  Legendre(double c, double s) {
    p[0][0] = 1.0;
    dp[0][0] = 0.0;
    for (int m = 0; m <= N; ++m) {
      if (m >= 1) {
        if (m == 1) {
          q[1][1] = 1.0;
          p[1][1] = s;
          dp[1][1] = c;
        } else {
          const double k = std::sqrt((2.0 * m - 1.0) / (2.0 * m));
          q[m][m] = k * p[m - 1][m - 1];
          p[m][m] = k * s * p[m - 1][m - 1];
          dp[m][m] = k * (c * p[m - 1][m - 1] + s * dp[m - 1][m - 1]);
        }
      }
      for (int n = m + 1; n <= N; ++n) {
        const double a = (2.0 * n - 1.0) / std::sqrt(double(n * n - m * m));
        const double b = n - 2 >= m
                             ? std::sqrt(double((n - 1) * (n - 1) - m * m)) /
                                   std::sqrt(double(n * n - m * m))
                             : 0.0;
        const double p2 = n - 2 >= m ? p[n - 2][m] : 0.0;
        const double dp2 = n - 2 >= m ? dp[n - 2][m] : 0.0;
        p[n][m] = a * c * p[n - 1][m] - b * p2;
        dp[n][m] = a * (c * dp[n - 1][m] - s * p[n - 1][m]) - b * dp2;
        if (m >= 1) {
          const double q2 = n - 2 >= m ? q[n - 2][m] : 0.0;
          q[n][m] = a * c * q[n - 1][m] - b * q2;
        }
      }
    }
  }
};

struct Vector3 {
  double x = 0.0, y = 0.0, z = 0.0;
};

bool finite(double v) { return std::isfinite(v); }

}  // namespace

const WorldMagneticModel& WorldMagneticModel::wmm2025() {
  static const WorldMagneticModel model = [] {
    WorldMagneticModel w;
    w.epoch_year_ = kWmm2025Epoch;
    for (const CoefficientRow& row : kWmm2025Rows) {
      w.g_[row.n][row.m] = row.g;
      w.h_[row.n][row.m] = row.h;
      w.dg_[row.n][row.m] = row.dg;
      w.dh_[row.n][row.m] = row.dh;
    }
    return w;
  }();
  return model;
}

imulab::Result<MagneticField> WorldMagneticModel::field(const GeodeticPosition& where,
                                                        double year) const {
  if (!finite(where.latitude_deg) || !finite(where.longitude_deg) || !finite(where.height_km) ||
      !finite(year)) {
    return make_error(ErrorKind::InvalidArgument, "WMM: non-finite position or date");
  }
  if (where.latitude_deg < -90.0 || where.latitude_deg > 90.0) {
    return make_error(ErrorKind::InvalidArgument,
                      "WMM: latitude " + std::to_string(where.latitude_deg) +
                          " deg outside [-90, 90]");
  }
  if (year < epoch_year() || year > valid_until_year()) {
    return make_error(ErrorKind::InvalidArgument,
                      "WMM: year " + std::to_string(year) + " outside the model validity [" +
                          std::to_string(epoch_year()) + ", " +
                          std::to_string(valid_until_year()) + "]");
  }

  // 1. Geodetic -> geocentric spherical.
  const double lat = where.latitude_deg * kRadPerDeg;
  const double lon = where.longitude_deg * kRadPerDeg;
  const double h = where.height_km;
  const double sin_lat = std::sin(lat);
  const double cos_lat = where.latitude_deg == 90.0 || where.latitude_deg == -90.0
                             ? 0.0
                             : std::cos(lat);
  const double rc = kWgs84SemiMajor_km / std::sqrt(1.0 - kWgs84Ecc2 * sin_lat * sin_lat);
  const double p = (rc + h) * cos_lat;               // distance from the rotation axis
  const double z = (rc * (1.0 - kWgs84Ecc2) + h) * sin_lat;
  const double r = std::hypot(p, z);
  if (!(r > 0.0)) {
    return make_error(ErrorKind::InvalidArgument, "WMM: position at the Earth's centre");
  }
  const double sin_latc = z / r;  // sin phi' = cos theta
  const double cos_latc = p / r;  // cos phi' = sin theta (>= 0)

  // 2./3. Spherical harmonic sums, main field and secular variation together.
  const Legendre leg(sin_latc, cos_latc);
  const double dt = year - epoch_year();
  std::array<double, N + 1> cos_ml{}, sin_ml{};
  for (int m = 0; m <= N; ++m) {
    cos_ml[m] = std::cos(m * lon);
    sin_ml[m] = std::sin(m * lon);
  }
  Vector3 b;   // X', Y', Z'
  Vector3 db;  // their rates
  const double ratio = kReferenceRadius_km / r;
  double ratio_pow = ratio * ratio;  // (a/r)^(n+2), starts at n = 0
  for (int n = 1; n <= N; ++n) {
    ratio_pow *= ratio;
    Vector3 sum, dsum;
    for (int m = 0; m <= n; ++m) {
      const double gt = g_[n][m] + dt * dg_[n][m];
      const double ht = h_[n][m] + dt * dh_[n][m];
      const double cm = cos_ml[m], sm = sin_ml[m];
      const double a_main = gt * cm + ht * sm;
      const double a_sv = dg_[n][m] * cm + dh_[n][m] * sm;
      // -dP/dphi' = +dP/dtheta
      sum.x += a_main * leg.dp[n][m];
      dsum.x += a_sv * leg.dp[n][m];
      sum.z += a_main * leg.p[n][m];
      dsum.z += a_sv * leg.p[n][m];
      if (m >= 1) {
        sum.y += m * (gt * sm - ht * cm) * leg.q[n][m];
        dsum.y += m * (dg_[n][m] * sm - dh_[n][m] * cm) * leg.q[n][m];
      }
    }
    b.x += ratio_pow * sum.x;
    b.y += ratio_pow * sum.y;
    b.z -= (n + 1) * ratio_pow * sum.z;
    db.x += ratio_pow * dsum.x;
    db.y += ratio_pow * dsum.y;
    db.z -= (n + 1) * ratio_pow * dsum.z;
  }

  // 4. Rotate by psi = phi' - phi about the east axis, back to geodetic NED.
  const double cos_psi = cos_latc * cos_lat + sin_latc * sin_lat;
  const double sin_psi = sin_latc * cos_lat - cos_latc * sin_lat;
  auto rotate = [&](const Vector3& v) {
    return Vector3{v.x * cos_psi - v.z * sin_psi, v.y, v.x * sin_psi + v.z * cos_psi};
  };
  const Vector3 ned = rotate(b);
  const Vector3 dned = rotate(db);

  MagneticField f{};
  f.north_nT = ned.x;
  f.east_nT = ned.y;
  f.down_nT = ned.z;
  f.d_north_nT_per_year = dned.x;
  f.d_east_nT_per_year = dned.y;
  f.d_down_nT_per_year = dned.z;
  const double hh = std::hypot(ned.x, ned.y);
  const double ff = std::hypot(hh, ned.z);
  f.horizontal_nT = hh;
  f.total_nT = ff;
  f.inclination_deg = std::atan2(ned.z, hh) * kDegPerRad;
  const double dh_dt = hh > 0.0 ? (ned.x * dned.x + ned.y * dned.y) / hh : 0.0;
  f.d_inclination_deg_per_year =
      ff > 0.0 ? (hh * dned.z - ned.z * dh_dt) / (ff * ff) * kDegPerRad : 0.0;
  if (hh > 0.0) {
    f.declination_deg = std::atan2(ned.y, ned.x) * kDegPerRad;
    f.d_declination_deg_per_year = (ned.x * dned.y - ned.y * dned.x) / (hh * hh) * kDegPerRad;
  } else {
    f.declination_deg = std::numeric_limits<double>::quiet_NaN();
    f.d_declination_deg_per_year = std::numeric_limits<double>::quiet_NaN();
  }
  return f;
}

double decimal_year(int year, int month, int day) {
  static constexpr int kDaysBeforeMonth[12] = {0, 31, 59, 90, 120, 151, 181, 212, 243, 273, 304, 334};
  const bool leap = (year % 4 == 0 && year % 100 != 0) || year % 400 == 0;
  const int m = month < 1 ? 1 : (month > 12 ? 12 : month);
  int day_of_year = kDaysBeforeMonth[m - 1] + day;
  if (leap && m > 2) ++day_of_year;
  const double days_in_year = leap ? 366.0 : 365.0;
  return year + (day_of_year - 1) / days_in_year;
}

imulab::Result<WmmSite> parse_wmm_site(const std::string& text) {
  const auto bad = [&text](const std::string& why) {
    return make_error(ErrorKind::InvalidArgument, "--wmm '" + text + "' " + why);
  };
  const auto v = parse_number_list(text);
  if (!v || v->size() < 2 || v->size() > 4)
    return bad("must be LAT,LON[,HEIGHT_M[,YEAR]] in degrees, metres and a decimal year, e.g. 40.41,-1.11,915,2026.0");
  WmmSite site{(*v)[0], (*v)[1], v->size() > 2 ? (*v)[2] : 0.0, std::nullopt};
  if (v->size() > 3) site.decimal_year = (*v)[3];
  if (site.latitude_deg < -90.0 || site.latitude_deg > 90.0) return bad("latitude must be in [-90, 90] degrees");
  if (site.longitude_deg < -180.0 || site.longitude_deg > 360.0) return bad("longitude must be in [-180, 360] degrees");
  if (site.height_m < kWmmMinHeight_m || site.height_m > kWmmMaxHeight_m)
    return bad("height must be in [-1000, 850000] m above the ellipsoid (WMM2025's -1 km to 850 km)");
  const WorldMagneticModel& m = WorldMagneticModel::wmm2025();
  if (site.decimal_year && (*site.decimal_year < m.epoch_year() || *site.decimal_year > m.valid_until_year())) {
    char why[128];
    std::snprintf(why, sizeof why, "year %.6g is outside WMM2025's validity, %.1f to %.1f", *site.decimal_year,
                  m.epoch_year(), m.valid_until_year());
    return bad(why);
  }
  return site;
}

}  // namespace imulab::sim
