// Calibration files (src/calib/calibration_file.cpp, format in
// src/calib/README.md): `--calibration FILE` and a recording's header. An
// accepted file must also survive what the program does with it: write it
// back (to_toml) and read that again.
#include "calib/calibration_file.hpp"
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace imulab;
  auto r = calib::parse_calibration(fuzz::text(data, size), "fuzz.toml");
  fuzz::check_result(r);
  if (!r) return 0;
  auto again = calib::parse_calibration(calib::to_toml(*r), "fuzz.toml (written back)");
  if (!again) {  // what we wrote we must read: a finding, not a clear error
    std::fprintf(stderr, "fuzz: written-back calibration rejected: %s\n", again.error().to_string().c_str());
    std::abort();
  }
  return 0;
}
