// The report renderer's outputs, checked as text: the JSON (numbers stay
// numbers, missing ones null with "—"), the CSVs (RFC 4180) and the HTML
// (every table and figure there, nothing can break out of the data block,
// nothing outside the file is referenced).
#include "report/document.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <limits>
#include <regex>
#include <sstream>

#include "sample_document.hpp"
#include "web/assets.hpp"

namespace {

using namespace imulab::report;
using nlohmann::json;

const double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string read(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::filesystem::path temp_dir(const std::string& name) {
  auto d = std::filesystem::temp_directory_path() / ("imulab_test_report_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

Document small_document() {
  Document d{.title = "T", .subtitle = "S", .provenance = {{"seed", "1"}}};
  Table t{.id = "t1", .title = "Table 1", .caption = "c", .columns = {"name", "value [°]"}};
  t.rows.push_back({Cell::text("pi"), Cell::number(3.14159265358979, 2)});
  t.rows.push_back({Cell::text("missing"), Cell::number(kNaN)});
  t.rows.push_back({Cell::text("huge"), Cell::number(std::numeric_limits<double>::infinity())});
  t.rows.push_back({Cell::text("tiny negative"), Cell::number(-0.0001, 3)});
  Figure f{.id = "f1", .title = "Figure 1", .x_label = "x [s]", .y_label = "y [m]"};
  f.series.push_back(Series{.label = "s", .x = {1, 2, 3}, .y = {1, kNaN, 3}, .y_low = {0, 0, 0}, .y_high = {2, 2, 2},
                            .style = SeriesStyle::LinePoints});
  d.sections.push_back(Section{.id = "a", .title = "A", .blocks = {Paragraph{"hello"}, t, f}});
  return d;
}

TEST(ReportJson, NumbersStayNumbersAndMissingOnesAreNullShownAsDash) {
  const json j = to_json(small_document());
  EXPECT_EQ(j["title"], "T");
  EXPECT_EQ(j["provenance"][0]["key"], "seed");
  const auto& blocks = j["sections"][0]["blocks"];
  ASSERT_EQ(blocks.size(), 3u);
  EXPECT_EQ(blocks[0]["type"], "paragraph");
  const auto& rows = blocks[1]["rows"];
  EXPECT_TRUE(rows[0][1]["value"].is_number_float());
  EXPECT_DOUBLE_EQ(rows[0][1]["value"].get<double>(), 3.14159265358979);  // full precision, not the 2 decimals shown
  EXPECT_EQ(rows[0][1]["text"], "3.14");
  EXPECT_EQ(rows[0][1]["decimals"], 2);
  EXPECT_TRUE(rows[1][1]["value"].is_null());
  EXPECT_EQ(rows[1][1]["text"], "—");
  EXPECT_TRUE(rows[2][1]["value"].is_null());
  EXPECT_EQ(rows[2][1]["text"], "—");
  EXPECT_EQ(rows[3][1]["text"], "0.000");  // no "-0.000"
  EXPECT_FALSE(rows[0][0].contains("value"));
  EXPECT_EQ(rows[0][0]["text"], "pi");
  const auto& fig = blocks[2];
  EXPECT_EQ(fig["type"], "figure");
  EXPECT_EQ(fig["series"][0]["style"], "line+points");
  EXPECT_TRUE(fig["series"][0]["y"][1].is_null());
  EXPECT_EQ(fig["series"][0]["y_high"][2], 2.0);
  // Parsable by a strict JSON reader: no NaN tokens.
  EXPECT_EQ(j.dump().find("NaN"), std::string::npos);
  EXPECT_NO_THROW(json::parse(j.dump()));
}

TEST(ReportCsv, Rfc4180QuotingHeaderFirstFullPrecisionCrlf) {
  Document d;
  Table t{.id = "q", .columns = {"a,b", "say \"hi\"", "plain"}};
  t.rows.push_back({Cell::text("x\ny"), Cell::number(0.1 + 0.2, 1), Cell::number(kNaN)});
  t.rows.push_back({Cell::text("ok"), Cell::number(-1e-20, 3), Cell::number(12345678.125, 0)});
  d.sections.push_back(Section{.id = "s", .blocks = {t}});
  const auto dir = temp_dir("csv");
  ASSERT_TRUE(write_table_csvs(d, dir).ok());
  EXPECT_EQ(read(dir / "q.csv"),
            "\"a,b\",\"say \"\"hi\"\"\",plain\r\n"
            "\"x\ny\",0.30000000000000004,\r\n"
            "ok,-1e-20,12345678.125\r\n");
  std::filesystem::remove_all(dir);
}

TEST(ReportCsv, EveryTableOfTheSampleBecomesAFileWithItsRows) {
  const auto doc = sample::sample_document();
  const auto dir = temp_dir("sample");
  ASSERT_TRUE(write_table_csvs(doc, dir).ok());
  for (const auto& s : doc.sections)
    for (const auto& b : s.blocks)
      if (const auto* t = std::get_if<Table>(&b)) {
        const auto text = read(dir / (t->id + ".csv"));
        ASSERT_FALSE(text.empty()) << t->id;
        size_t lines = 0;
        for (size_t p = 0; (p = text.find("\r\n", p)) != std::string::npos; p += 2) ++lines;
        EXPECT_EQ(lines, t->rows.size() + 1) << t->id;  // no cell of the sample holds a line break
      }
  std::filesystem::remove_all(dir);
}

TEST(ReportCsv, FailureNamesTheFileInOneLine) {
  const auto doc = small_document();
  const auto dir = std::filesystem::path("/nonexistent-imulab-dir/deeper");
  auto s = write_table_csvs(doc, dir);
  ASSERT_FALSE(s.ok());
  const auto msg = s.error().to_string();
  EXPECT_NE(msg.find("/nonexistent-imulab-dir/deeper/t1.csv"), std::string::npos) << msg;
  EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
}

TEST(ReportCsv, AnIdThatIsNotAFileNameOrRepeatedIsRefused) {
  for (const char* bad : {"../escape", "a/b", "", ".hidden"}) {
    Document d;
    d.sections.push_back(Section{.blocks = {Table{.id = bad}}});
    auto s = write_table_csvs(d, std::filesystem::temp_directory_path());
    ASSERT_FALSE(s.ok()) << bad;
    EXPECT_EQ(s.error().kind, imulab::ErrorKind::InvalidArgument);
  }
  Document d;
  d.sections.push_back(Section{.blocks = {Table{.id = "same"}, Table{.id = "same"}}});
  const auto dir = temp_dir("dup");
  EXPECT_FALSE(write_table_csvs(d, dir).ok());
  std::filesystem::remove_all(dir);
}

// The text of the one <script type="application/json"> data block.
std::string data_block(const std::string& html) {
  const std::string open = "<script type=\"application/json\" id=\"imulab-report-data\">";
  const auto b = html.find(open);
  if (b == std::string::npos) return {};
  const auto e = html.find("</script>", b + open.size());
  return html.substr(b + open.size(), e - b - open.size());
}

TEST(ReportHtml, DataCannotBreakOutOfItsScriptBlock) {
  Document d;
  d.title = "</script><script>alert(1)</script>";
  d.sections.push_back(Section{.id = "s", .title = "<!-- x", .blocks = {Paragraph{"</SCRIPT> <b>bold?</b> & done"}}});
  const auto html = render_html(d);
  // The data block ends at the first "</script" whatever its case: it must
  // still be the whole document's JSON, which parses back to the same text.
  const auto data = data_block(html);
  ASSERT_FALSE(data.empty());
  json j;
  ASSERT_NO_THROW(j = json::parse(data));
  EXPECT_EQ(j["title"], d.title);
  EXPECT_EQ(j["sections"][0]["blocks"][0]["text"], "</SCRIPT> <b>bold?</b> & done");
  EXPECT_EQ(data.find('<'), std::string::npos);
  // And as HTML text, escaped.
  EXPECT_NE(html.find("<title>&lt;/script&gt;&lt;script&gt;alert(1)&lt;/script&gt;</title>"), std::string::npos);
  EXPECT_NE(html.find("<p>&lt;/SCRIPT&gt; &lt;b&gt;bold?&lt;/b&gt; &amp; done</p>"), std::string::npos);
  EXPECT_EQ(html.find("<script>alert"), std::string::npos);
  // Exactly two scripts: the data and report.js.
  size_t scripts = 0;
  for (size_t p = 0; (p = html.find("<script", p)) != std::string::npos; ++p) ++scripts;
  EXPECT_EQ(scripts, 2u);
}

TEST(ReportHtml, InlinesTheStyleSheetAndTheBundleAndReferencesNothingOutside) {
  const auto html = render_html(sample::sample_document());
  const auto js = imulab::web::find_asset("report.js");
  const auto css = imulab::web::find_asset("uPlot.min.css");
  ASSERT_TRUE(js && css);
  EXPECT_NE(html.find(std::string(css->bytes)), std::string::npos);
  EXPECT_NE(html.find(std::string(js->bytes.substr(0, 200))), std::string::npos);
  // No URL of any kind: no scheme, no src=, no href= but in-page anchors,
  // no CSS url() or @import, no protocol-relative //host.
  const std::regex scheme(R"((https?|ftp|wss?|file):)", std::regex::icase);
  EXPECT_FALSE(std::regex_search(html, scheme));
  EXPECT_EQ(html.find(" src="), std::string::npos);
  EXPECT_EQ(html.find("url("), std::string::npos);
  EXPECT_EQ(html.find("@import"), std::string::npos);
  std::smatch m;
  const std::regex href(R"re(href="([^"]*)")re");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), href); it != std::sregex_iterator(); ++it)
    EXPECT_EQ((*it)[1].str().front(), '#') << (*it)[1].str();
  EXPECT_NE(html.find("Content-Security-Policy"), std::string::npos);
}

TEST(ReportHtml, EveryTableFigureAndSectionIsThereWithTheTableOfContents) {
  const auto doc = sample::sample_document({.broken = true});
  const auto html = render_html(doc);
  size_t tables = 0, figures = 0;
  for (const auto& s : doc.sections) {
    EXPECT_NE(html.find("<section id=\"section-" + s.id + "\">"), std::string::npos) << s.id;
    EXPECT_NE(html.find("href=\"#section-" + s.id + "\""), std::string::npos) << s.id;
    for (const auto& b : s.blocks) {
      if (const auto* t = std::get_if<Table>(&b)) {
        ++tables;
        EXPECT_NE(html.find("data-table-id=\"" + t->id + "\""), std::string::npos) << t->id;
        EXPECT_NE(html.find("href=\"#table-" + t->id + "\""), std::string::npos) << t->id;
      } else if (const auto* f = std::get_if<Figure>(&b)) {
        ++figures;
        EXPECT_NE(html.find("data-figure-id=\"" + f->id + "\""), std::string::npos) << f->id;
        EXPECT_NE(html.find("href=\"#figure-" + f->id + "\""), std::string::npos) << f->id;
      }
    }
  }
  EXPECT_GE(tables, 2u);
  EXPECT_GE(figures, 6u);
  // The table body: numbers with their decimals, right-aligned; missing as "—".
  EXPECT_NE(html.find("<td class=\"num\">-80</td><td class=\"num\">100</td><td class=\"num\">-79.787</td>"),
            std::string::npos);
  EXPECT_NE(html.find("<td class=\"num\">—</td>"), std::string::npos);
  // Provenance, escaped.
  EXPECT_NE(html.find("<th scope=\"row\">seed</th><td>6</td>"), std::string::npos);
  EXPECT_NE(html.find("&lt;/script&gt;&lt;script&gt;alert(1)"), std::string::npos);
  EXPECT_NE(html.find("@media print"), std::string::npos);
  // The data block is the document's JSON, figures included.
  EXPECT_EQ(json::parse(data_block(html)), to_json(doc));
}

}  // namespace
