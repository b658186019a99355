// CSV import (src/calib/csv_import.cpp): `calibrate --from FILE.csv` and the
// rawlogs. The first input byte picks the options (unit, columns by number
// or by name, delimiter) so the fuzzer explores every branch of the column
// finder; the rest is the file's text.
#include "calib/csv_import.hpp"
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace imulab;
  if (size == 0) return 0;
  const uint8_t k = data[0];
  calib::CsvImportOptions o;
  static const calib::CsvUnit kUnits[] = {calib::CsvUnit::Gauss, calib::CsvUnit::Microtesla,
                                          calib::CsvUnit::CountsPerGauss, calib::CsvUnit::G,
                                          calib::CsvUnit::Mps2, calib::CsvUnit::CountsPerG};
  o.unit = kUnits[k % 6];
  o.gain = (k & 0x08) ? 0.0 : 1090.0;  // 0: missing gain for the counts units, an error to report
  if (k & 0x10) o.columns = std::array<int, 3>{1 + (k >> 6), 2, 3};
  if (k & 0x20) o.column_names = std::array<std::string, 3>{"x", "y", "z"};
  if (k & 0x40) o.time_column = "t";
  o.delimiter = (k & 0x80) ? ';' : ',';
  fuzz::check_result(calib::parse_xyz_csv(fuzz::text(data + 1, size - 1), "fuzz.csv", o));
  return 0;
}
