#pragma once
// A report as data: sections of paragraphs, tables and figures, with no
// layout in it. `imulab study` builds one; render_html() turns it into one
// self-contained HTML file (figures drawn in the browser by uPlot, bundled
// from web/src/report and inlined), to_json() into the machine-readable form
// written beside it, write_table_csv() into one CSV per table.
#include <filesystem>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "core/result.hpp"

namespace imulab::report {

// One cell: a number (with the digits to show) or text. A missing value is
// text "—", never NaN.
struct Cell {
  std::variant<std::string, double> value;
  int decimals = 3;  // for numbers
  static Cell text(std::string s) { return Cell{std::move(s), 0}; }
  static Cell number(double v, int decimals = 3) { return Cell{v, decimals}; }
};

struct Table {
  std::string id;       // unique in the document; also the CSV's file name (id + ".csv")
  std::string title;    // "Table 9 — accelerometer accuracy, roll (°)"
  std::string caption;  // what the columns mean, units, where the reference values come from
  std::vector<std::string> columns;  // header, units in brackets: "mean [°]"
  std::vector<std::vector<Cell>> rows;
};

enum class SeriesStyle { Line, Points, LinePoints };

struct Series {
  std::string label;
  std::vector<double> x;
  std::vector<double> y;
  // Optional band drawn around y (confidence interval, ±σ): empty, or the
  // same length as x.
  std::vector<double> y_low;
  std::vector<double> y_high;
  SeriesStyle style = SeriesStyle::Line;
};

struct Figure {
  std::string id;       // unique in the document
  std::string title;    // "Figure 20 — measured vs reference roll"
  std::string caption;
  std::string x_label;  // with units: "reference angle [°]"
  std::string y_label;
  bool log_x = false;   // Allan deviation plots: both logarithmic
  bool log_y = false;
  bool equal_aspect = false;  // magnetometer ellipse/circle: same scale on both axes
  std::vector<Series> series;
};

struct Paragraph {
  std::string text;  // plain text; rendered escaped
};

using Block = std::variant<Paragraph, Table, Figure>;

struct Section {
  std::string id;
  std::string title;
  std::vector<Block> blocks;  // in reading order
};

struct Document {
  std::string title;
  std::string subtitle;
  // Provenance shown at the top: ("seed", "1"), ("program", "imulab 0.1.0"), ...
  std::vector<std::pair<std::string, std::string>> provenance;
  std::vector<Section> sections;
};

// The document as JSON (the same structure; numbers as numbers).
nlohmann::json to_json(const Document& document);

// One HTML file that opens offline: the document's JSON, the uPlot style
// sheet and the bundled report.js inlined; every figure drawn on load.
std::string render_html(const Document& document);

// Every table as DIR/<id>.csv (RFC 4180, header row first, numbers with
// full precision). Fails naming the file that could not be written.
Result<void> write_table_csvs(const Document& document, const std::filesystem::path& dir);

}  // namespace imulab::report
