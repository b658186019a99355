// Command-line specs that are parsed by the libraries: `eval broad --sweep
// FILTER.PARAM=A:B:N|LIST` (src/eval), `--mag` (src/sim) and `--unit` of CSV import (src/calib). The first byte
// picks the parser. (--turn and --attitude are parsed inside
// apps/imulab/session.cpp, not a library: not reached here.)
#include "calib/csv_import.hpp"
#include "eval/evaluate.hpp"
#include "fuzz_common.hpp"
#include "sim/stick.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace imulab;
  if (size == 0) return 0;
  const std::string s = fuzz::text(data + 1, size - 1);
  switch (data[0] % 3) {
    case 0: {
      auto r = eval::parse_sweep(s);
      fuzz::check_result(r);
      if (r && r->values.empty()) std::abort();  // a sweep of nothing must be an error
      break;
    }
    case 1: fuzz::check_result(sim::parse_magnetometer_choice(s)); break;
    default: fuzz::check_result(calib::parse_csv_unit(s)); break;
  }
  return 0;
}
