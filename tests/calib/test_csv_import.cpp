// CSV import of x, y, z columns recorded elsewhere: header names or column
// numbers, units to SI, bad lines named by number; the rawlogs files when present.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "calib/csv_import.hpp"

using namespace imulab;
using namespace imulab::calib;

TEST(CsvImport, HeaderColumnsFoundByAxisNameAndCountsToMicrotesla) {
  const std::string text = "t_s,mag_x_raw,mag_y_raw,mag_z_raw\r\n0.01,1090,-545,0\r\n\r\n# note\n0.02,0,2180,-1090\n";
  CsvImportOptions o;
  o.unit = CsvUnit::CountsPerGauss;
  o.gain = 1090;
  auto r = parse_xyz_csv(text, "m.csv", o);
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  ASSERT_EQ(r->xyz.size(), 2u);
  EXPECT_EQ(r->xyz[0], Vec3(100, -50, 0));  // 1 Ga = 100 µT
  EXPECT_EQ(r->xyz[1], Vec3(0, 200, -100));
  EXPECT_EQ(r->t_s, (std::vector<double>{0.01, 0.02}));
  EXPECT_EQ(r->column_names[2], "mag_z_raw");
  EXPECT_TRUE(r->magnetic);
  EXPECT_EQ(r->skipped_lines, 2u);
}

TEST(CsvImport, ColumnNumbersUnitsAndNoHeader) {
  CsvImportOptions o;
  o.unit = CsvUnit::G;
  o.columns = std::array<int, 3>{3, 1, 2};
  auto r = parse_xyz_csv("1,2,0.5,9\n0,0,-1,9\n", "a.csv", o);
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_EQ(r->xyz[0], Vec3(0.5, 1, 2) * 9.80665);
  EXPECT_FALSE(r->magnetic);
  CsvImportOptions gauss;
  gauss.unit = CsvUnit::Gauss;
  auto g = parse_xyz_csv("0.25,-0.5,1\n", "g.csv", gauss);
  ASSERT_TRUE(g.ok());
  EXPECT_EQ(g->xyz[0], Vec3(25, -50, 100));
  CsvImportOptions counts_g;
  counts_g.unit = CsvUnit::CountsPerG;
  counts_g.gain = 256;
  auto c = parse_xyz_csv("acc_x;acc_y;acc_z\n256;-128;0\n", "c.csv", [&] { auto x = counts_g; x.delimiter = ';'; return x; }());
  ASSERT_TRUE(c.ok()) << c.error().to_string();
  EXPECT_EQ(c->xyz[0], Vec3(9.80665, -9.80665 / 2, 0));
  CsvImportOptions named;
  named.unit = CsvUnit::Mps2;
  named.column_names = std::array<std::string, 3>{"A", "B", "C"};
  auto n = parse_xyz_csv("c,b,a\n3,2,1\n", "n.csv", named);
  ASSERT_TRUE(n.ok()) << n.error().to_string();
  EXPECT_EQ(n->xyz[0], Vec3(1, 2, 3));
  EXPECT_EQ(parse_csv_unit("counts-per-gauss").value(), CsvUnit::CountsPerGauss);
  EXPECT_FALSE(parse_csv_unit("furlongs").ok());
}

TEST(CsvImport, ColumnNumbersDecideTheHeaderAndARateGivesTheTimes) {
  // SisFall's rows: nine columns, the last ending in ';'. With x, y, z given
  // by number the first row is data (its columns 1-3 are numbers), not a header.
  CsvImportOptions o;
  o.unit = CsvUnit::CountsPerG;
  o.gain = 256;  // SisFall ADXL345: 13 bits over ±16 g = 1/256 g per count
  o.columns = std::array<int, 3>{1, 2, 3};
  o.sample_rate_hz = 200.0;
  const std::string text = "   7,-255, -13,  -1;\r\n   6,-256, -11, -34;\r\n   0,-260,  -7, -63;\r\n";
  auto r = parse_xyz_csv(text, "sisfall.txt", o);
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  ASSERT_EQ(r->xyz.size(), 3u);
  EXPECT_EQ(r->xyz[0], Vec3(7, -255, -13) * (9.80665 / 256));
  EXPECT_EQ(r->column_names[0], "column 1");
  EXPECT_EQ(r->t_s, (std::vector<double>{0.0, 0.005, 0.01}));
  // A real header with the same numbers given is still a header.
  auto h = parse_xyz_csv("ax,ay,az,note\n1,2,3,a\n", "h.csv", o);
  ASSERT_TRUE(h.ok()) << h.error().to_string();
  EXPECT_EQ(h->xyz.size(), 1u);
  EXPECT_EQ(h->column_names[2], "az");
  // A time column wins over the rate.
  CsvImportOptions timed;
  timed.sample_rate_hz = 50.0;
  auto t = parse_xyz_csv("time,x,y,z\n2.5,1,2,3\n2.6,1,2,3\n", "t.csv", timed);
  ASSERT_TRUE(t.ok()) << t.error().to_string();
  EXPECT_EQ(t->t_s, (std::vector<double>{2.5, 2.6}));
  timed.sample_rate_hz = 0.0;
  auto bad = parse_xyz_csv("1,2,3\n", "r.csv", timed);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().to_string(), "r.csv: parse error: the sample rate must be above 0 Hz");
}

TEST(CsvImport, BadLinesAreNamedByNumber) {
  CsvImportOptions o;
  auto bad = parse_xyz_csv("x,y,z\n1,2,3\n4,five,6\n", "b.csv", o);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().to_string(), "b.csv: parse error: line 3: column 2 ('y') is not a number: 'five'");
  auto short_line = parse_xyz_csv("x,y,z\n1,2,3\n4,5\n", "s.csv", o);
  ASSERT_FALSE(short_line.ok());
  EXPECT_EQ(short_line.error().message, "line 3: 2 fields, the first row has 3");
  auto ambiguous = parse_xyz_csv("acc_x,mag_x,y,z\n1,2,3,4\n", "a.csv", o);
  ASSERT_FALSE(ambiguous.ok());
  EXPECT_EQ(ambiguous.error().message, "line 1: 2 header columns name axis x: give the columns by name or number");
  auto wide = parse_xyz_csv("1,2,3,4\n", "w.csv", o);
  ASSERT_FALSE(wide.ok());
  EXPECT_NE(wide.error().message.find("give the x, y, z column numbers"), std::string::npos);
  CsvImportOptions counts;
  counts.unit = CsvUnit::CountsPerGauss;  // no gain
  EXPECT_FALSE(parse_xyz_csv("1,2,3\n", "c.csv", counts).ok());
  EXPECT_FALSE(parse_xyz_csv("x,y,z\n", "e.csv", o).ok());
  EXPECT_FALSE(parse_xyz_csv("1,2,nan\n", "n.csv", o).ok());
}

TEST(CsvImport, RawlogsFiles) {
  const std::string dir = std::string(IMULAB_SHARED_DATA_DIR) + "/rawlogs/";
  const std::string sphere = dir + "sensor-fusion__set-2_full-sphere_hmc5883l_compass.csv";
  const std::string razor = dir + "razor-9dof-ahrs__magnetom.csv";
  if (!std::filesystem::exists(sphere) || !std::filesystem::exists(razor)) {
    GTEST_SKIP() << "no " << dir << " files (../shared/data absent)";
  }
  CsvImportOptions o;
  o.unit = CsvUnit::CountsPerGauss;
  o.gain = 1090;
  auto s = load_xyz_csv(sphere, o);
  ASSERT_TRUE(s.ok()) << s.error().to_string();
  EXPECT_EQ(s->xyz.size(), 8190u);  // data README
  EXPECT_EQ(s->t_s.size(), 8190u);
  EXPECT_EQ(s->xyz[0], Vec3(263, -368, -424) * (100.0 / 1090));  // its first data row
  auto r = load_xyz_csv(razor, o);
  ASSERT_TRUE(r.ok()) << r.error().to_string();
  EXPECT_EQ(r->xyz.size(), 5084u);
  EXPECT_TRUE(r->t_s.empty());
}

TEST(CsvImport, RawlogsSisFallAccelerometerByColumnNumber) {
  const std::string path = std::string(IMULAB_SHARED_DATA_DIR) + "/rawlogs/SisFall__D07_SA01_R01.txt";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "no " << path << " (../shared/data absent)";
  // SisFall__Readme.txt: columns 1-3 the ADXL345 in counts, 13 bits over ±16 g,
  // 200 Hz, no header and no time column.
  CsvImportOptions o;
  o.unit = CsvUnit::CountsPerG;
  o.gain = 8192.0 / 32.0;
  o.columns = std::array<int, 3>{1, 2, 3};
  o.sample_rate_hz = 200.0;
  auto s = load_xyz_csv(path, o);
  ASSERT_TRUE(s.ok()) << s.error().to_string();
  ASSERT_EQ(s->xyz.size(), 2400u);  // every line of the file: the first is data, not a header
  EXPECT_EQ(s->xyz[0], Vec3(7, -255, -13) * (9.80665 / 256));
  EXPECT_DOUBLE_EQ(s->t_s.back(), 2399.0 / 200.0);  // D07 lasts 12 s
  // Known truth: a person sitting down and up slowly is mostly at rest, so
  // the median |a| is 1 g (measured 1.015 g: the chip's own scale and bias).
  std::vector<double> norms;
  for (const auto& a : s->xyz) norms.push_back(a.norm() / 9.80665);
  std::nth_element(norms.begin(), norms.begin() + norms.size() / 2, norms.end());
  EXPECT_NEAR(norms[norms.size() / 2], 1.0, 0.03);
}

TEST(CsvImport, SisFallFormatStatedColumnMapCrlfAndTerminators) {
  // Three SisFall rows as its files hold them (Readme.txt): nine integers,
  // ", " separated and right-aligned, the last ending in ';', CRLF, no header.
  const std::string text =
      "  17,-255, -13,  -1,  -3,  18,  14,-996,  70;\r\n"
      "   6,4095, -11, -34,  -9,  14,  13,-1002,  82;\r\n"
      "   0,-260,  -7, -63, -11,  12,  13,-1007,  96;\r\n";
  auto adxl = parse_xyz_csv(text, "sf.txt", sisfall_options(SisFallSensor::Adxl345));
  ASSERT_TRUE(adxl.ok()) << adxl.error().to_string();
  // Row 2 holds the ADXL345's 13-bit full scale (+4095): clipped, left out.
  ASSERT_EQ(adxl->xyz.size(), 2u);
  EXPECT_EQ(adxl->saturated_rows, 1u);
  EXPECT_EQ(adxl->first_saturated_line, 2u);
  EXPECT_EQ(adxl->xyz[0], Vec3(17, -255, -13) * (9.80665 / 256));  // 32 g / 2^13 per count
  EXPECT_EQ(adxl->xyz[1], Vec3(0, -260, -7) * (9.80665 / 256));
  EXPECT_EQ(adxl->t_s, (std::vector<double>{0.0, 0.01}));  // rows 0 and 2 at 200 Hz
  // The MMA8451Q's last column carries the ';' terminator.
  auto mma = parse_xyz_csv(text, "sf.txt", sisfall_options(SisFallSensor::Mma8451q));
  ASSERT_TRUE(mma.ok()) << mma.error().to_string();
  ASSERT_EQ(mma->xyz.size(), 3u);
  EXPECT_EQ(mma->saturated_rows, 0u);
  EXPECT_EQ(mma->xyz[2], Vec3(13, -1007, 96) * (9.80665 / 1024));  // 16 g / 2^14 per count
  EXPECT_EQ(mma->column_names[2], "column 9");
  // Without the terminator stripped, '70;' is not a number: row 1 is taken
  // for a header and row 2 refused. The format matters.
  CsvImportOptions plain = sisfall_options(SisFallSensor::Mma8451q);
  plain.line_terminator = 0;
  auto bad = parse_xyz_csv(text, "sf.txt", plain);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("line 2: column 9 ('70;') is not a number: '82;'"), std::string::npos) << bad.error().message;
  EXPECT_TRUE(parse_sisfall_sensor("MMA8451Q").ok());
  EXPECT_FALSE(parse_sisfall_sensor("itg3200").ok());
}

TEST(CsvImport, RawlogsSisFallBothAccelerometersByFormat) {
  const std::string path = std::string(IMULAB_SHARED_DATA_DIR) + "/rawlogs/SisFall__D07_SA01_R01.txt";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "no " << path << " (../shared/data absent)";
  auto adxl = load_xyz_csv(path, sisfall_options(SisFallSensor::Adxl345));
  auto mma = load_xyz_csv(path, sisfall_options(SisFallSensor::Mma8451q));
  ASSERT_TRUE(adxl.ok()) << adxl.error().to_string();
  ASSERT_TRUE(mma.ok()) << mma.error().to_string();
  ASSERT_EQ(adxl->xyz.size(), 2400u);
  ASSERT_EQ(mma->xyz.size(), 2400u);
  EXPECT_EQ(adxl->saturated_rows + mma->saturated_rows, 0u);  // sitting down slowly clips nothing
  EXPECT_TRUE(check_magnitudes(*adxl, path, "sisfall").ok());
  EXPECT_TRUE(check_magnitudes(*mma, path, "sisfall").ok());
  // Known truth: both chips sit on the same body-worn board, so each sample's
  // |a| must agree between them to within the chips' scale errors (a few %),
  // which also checks the two counts-per-g of the stated map against each other.
  std::vector<double> diff_g;
  for (size_t i = 0; i < 2400; ++i) diff_g.push_back(std::abs(adxl->xyz[i].norm() - mma->xyz[i].norm()) / 9.80665);
  std::nth_element(diff_g.begin(), diff_g.begin() + 1200, diff_g.end());
  EXPECT_LT(diff_g[1200], 0.05) << "median ||a_adxl| - |a_mma|| in g";
}

TEST(CsvImport, ColumnsOptionIsThreeDifferentNumbersFromOne) {
  const auto c = parse_csv_columns("2,3,4");
  ASSERT_TRUE(c.ok()) << c.error().to_string();
  EXPECT_EQ(*c, (std::array<int, 3>{2, 3, 4}));
  const auto any_order = parse_csv_columns(" 9 ,1,2147483647");
  ASSERT_TRUE(any_order.ok()) << any_order.error().to_string();
  EXPECT_EQ(*any_order, (std::array<int, 3>{9, 1, 2147483647}));
  for (const std::string t : {"0,1,2", "-1,2,3", "1,2,2147483648", "1,2", "1,2,3,4", "1.0,2,3", "", "x,y,z", "1,2,3junk"}) {
    const auto r = parse_csv_columns(t);
    ASSERT_FALSE(r.ok()) << t;
    EXPECT_EQ(r.error().message, "--columns '" + t + "' must be X,Y,Z column numbers, counted from 1, e.g. 2,3,4");
  }
  const auto twice = parse_csv_columns("2,3,2");
  ASSERT_FALSE(twice.ok());
  EXPECT_EQ(twice.error().message, "--columns '2,3,2' names column 2 for two axes (x and z)");
}
