// Command-line specs, each parsed by the library that owns it (fuzz/README.md):
// the first byte picks the parser (mod 9), the rest is the option's text.
//   0 `eval broad --sweep FILTER.PARAM=A:B:N|LIST` (src/eval)
//   1 `--mag` (src/sim)            2 CSV `--unit` (src/calib)
//   3 `--attitude R,P,H` (src/sim) 4 `--turn AXIS,DPS[,START_S]` (src/sim)
//   5 `--wmm LAT,LON[,H[,YEAR]]` (src/sim/wmm)
//   6 `--accel-offsets X,Y,Z` (src/devices/adxl345)
//   7 `calibrate --columns X,Y,Z` (src/calib)
//   8 `record|run --publish mqtt://HOST[:PORT]/TOPIC[?format=..&qos=..]` (src/mqtt)
// Besides a clear error for a refused text, an accepted value must be what
// the parser's header promises: finite and within the documented range.
#include <cmath>
#include <cstdio>

#include "calib/csv_import.hpp"
#include "devices/adxl345/adxl345.hpp"
#include "eval/evaluate.hpp"
#include "fuzz_common.hpp"
#include "mqtt/payload.hpp"
#include "sim/stick.hpp"
#include "sim/wmm/wmm.hpp"

namespace {

void require(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "fuzz: accepted value breaks its promise: %s\n", what);
    std::abort();
  }
}

bool within(double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; }

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace imulab;
  if (size == 0) return 0;
  const std::string s = fuzz::text(data + 1, size - 1);
  switch (data[0] % 9) {
    case 0: {
      auto r = eval::parse_sweep(s);
      fuzz::check_result(r);
      if (r) require(!r->values.empty(), "a sweep of nothing must be an error");
      break;
    }
    case 1: fuzz::check_result(sim::parse_magnetometer_choice(s)); break;
    case 2: fuzz::check_result(calib::parse_csv_unit(s)); break;
    case 3: {
      auto r = sim::parse_attitude(s);
      fuzz::check_result(r);
      if (r)
        require(within(r->roll_deg, -180, 180) && within(r->pitch_deg, -90, 90) && within(r->heading_deg, -360, 360),
                "attitude within roll [-180, 180], pitch [-90, 90], heading [-360, 360]");
      break;
    }
    case 4: {
      auto r = sim::parse_turn(s);
      fuzz::check_result(r);
      if (r) {
        const int k = r->axis - 'x';
        require(k >= 0 && k < 3 && r->board_axis == Vec3::Unit(k), "turn axis x, y or z, and its unit vector");
        require(within(r->rate_dps, -sim::kMaxTurnRate_dps, sim::kMaxTurnRate_dps), "turn rate within ±2000 °/s");
        require(within(r->start_s, 0.0, sim::kMaxTurnStart_s), "turn start in [0, 1e8] s");
        // What Session does with it: a start in the clock's int64 ns.
        require(from_seconds(r->start_s) >= Nanos(0), "turn start as clock time");
      }
      break;
    }
    case 5: {
      auto r = sim::parse_wmm_site(s);
      fuzz::check_result(r);
      if (r) {
        require(within(r->latitude_deg, -90, 90) && within(r->longitude_deg, -180, 360) &&
                    within(r->height_m, sim::kWmmMinHeight_m, sim::kWmmMaxHeight_m),
                "WMM site within latitude [-90, 90], longitude [-180, 360], height [-1000, 850000] m");
        require(!r->decimal_year || within(*r->decimal_year, 2025.0, 2030.0), "WMM year within 2025.0..2030.0");
        // Every accepted site has a field: the model refuses nothing the parser let through.
        const auto f = sim::WorldMagneticModel::wmm2025().field(
            {r->latitude_deg, r->longitude_deg, r->height_m / 1000.0}, r->decimal_year.value_or(2026.0));
        require(f.ok() && std::isfinite(f->total_nT) && f->total_nT > 0.0, "an accepted WMM site has a field");
      }
      break;
    }
    case 6: {
      auto r = devices::adxl345::parse_offsets(s);
      fuzz::check_result(r);
      if (r) {
        // int8_t holds only the register's range; what was read must write back as itself.
        char text[32];
        std::snprintf(text, sizeof text, "%d,%d,%d", (*r)[0], (*r)[1], (*r)[2]);
        auto again = devices::adxl345::parse_offsets(text);
        require(again.ok() && *again == *r, "accepted offsets written back read again");
      }
      break;
    }
    case 8: {
      auto r = mqtt::parse_url(s);
      fuzz::check_result(r);
      if (r)
        require(!r->host.empty() && r->port >= 1 && r->port <= 65535 && !r->topic.empty() &&
                    r->topic.back() != '/' && r->topic.find_first_of("+#") == std::string::npos && r->qos >= 0 &&
                    r->qos <= 2,
                "an MQTT URL with a host, a port 1..65535, a topic without wildcards or trailing '/', QoS 0..2");
      break;
    }
    case 7: {
      auto r = calib::parse_csv_columns(s);
      fuzz::check_result(r);
      if (r)
        require((*r)[0] >= 1 && (*r)[1] >= 1 && (*r)[2] >= 1 && (*r)[0] != (*r)[1] && (*r)[1] != (*r)[2] &&
                    (*r)[0] != (*r)[2],
                "columns counted from 1, three different");
      break;
    }
    default: break;
  }
  return 0;
}
