// The report renderer (issue 6, "The report"): the document as JSON, as one
// CSV per table, and as one self-contained HTML file whose figures
// web/src/report/report.ts draws with uPlot from the JSON inlined in it.
#include "report/document.hpp"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <set>
#include <string_view>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "web/assets.hpp"

namespace imulab::report {

namespace {

using nlohmann::json;

constexpr std::string_view kMissing = "—";  // U+2014, what document.hpp promises for a missing value

// JSON has no NaN or infinity; a missing number is null (and its cell shows "—").
json number_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json numbers(const std::vector<double>& v) {
  json a = json::array();
  for (double x : v) a.push_back(number_or_null(x));
  return a;
}

// The digits a reader sees: fixed with the cell's decimals. "-0.000" is
// shown as "0.000": the sign of a value that rounds to zero is noise.
std::string format_fixed(double v, int decimals) {
  if (!std::isfinite(v)) return std::string(kMissing);
  const int d = decimals < 0 ? 0 : (decimals > 17 ? 17 : decimals);
  std::string s = fmt::format("{:.{}f}", v, d);
  if (s.front() == '-' && s.find_first_not_of("-0.") == std::string::npos) s.erase(0, 1);
  return s;
}

std::string cell_text(const Cell& c) {
  if (const auto* s = std::get_if<std::string>(&c.value)) return *s;
  return format_fixed(std::get<double>(c.value), c.decimals);
}

bool cell_is_number(const Cell& c) { return std::holds_alternative<double>(c.value); }

const char* style_name(SeriesStyle s) {
  switch (s) {
    case SeriesStyle::Line: return "line";
    case SeriesStyle::Points: return "points";
    case SeriesStyle::LinePoints: return "line+points";
  }
  return "line";
}

json table_json(const Table& t) {
  json rows = json::array();
  for (const auto& row : t.rows) {
    json r = json::array();
    for (const auto& c : row) {
      if (cell_is_number(c)) {
        const double v = std::get<double>(c.value);
        r.push_back({{"value", number_or_null(v)}, {"decimals", c.decimals}, {"text", cell_text(c)}});
      } else {
        r.push_back({{"text", cell_text(c)}});
      }
    }
    rows.push_back(std::move(r));
  }
  return {{"type", "table"}, {"id", t.id},           {"title", t.title},
          {"caption", t.caption}, {"columns", t.columns}, {"rows", std::move(rows)}};
}

json figure_json(const Figure& f) {
  json series = json::array();
  for (const auto& s : f.series) {
    json j = {{"label", s.label}, {"style", style_name(s.style)}, {"x", numbers(s.x)}, {"y", numbers(s.y)}};
    if (!s.y_low.empty() || !s.y_high.empty()) {
      j["y_low"] = numbers(s.y_low);
      j["y_high"] = numbers(s.y_high);
    }
    series.push_back(std::move(j));
  }
  return {{"type", "figure"},       {"id", f.id},           {"title", f.title},
          {"caption", f.caption},   {"x_label", f.x_label}, {"y_label", f.y_label},
          {"log_x", f.log_x},       {"log_y", f.log_y},     {"equal_aspect", f.equal_aspect},
          {"series", std::move(series)}};
}

// ---- HTML ----

std::string escape_html(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

// Text inside <script> or <style> ends at the first "</script" or "</style"
// whatever the quoting (HTML §13.2.5.4, script data state), and "<!--" opens
// the script-data-escaped states. In JSON every '<' can be "\u003c" (it only
// occurs inside strings); in JavaScript "<\/" and "<\!--" mean the same in
// strings, regular expressions and comments; CSS has no such text.
std::string escape_json_for_script(std::string_view s) {
  std::string out;
  out.reserve(s.size() + 16);
  for (char c : s) {
    if (c == '<') out += "\\u003c";
    else out += c;
  }
  return out;
}

std::string replace_all(std::string s, std::string_view from, std::string_view to) {
  for (size_t p = 0; (p = s.find(from, p)) != std::string::npos; p += to.size()) s.replace(p, from.size(), to);
  return s;
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (auto& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// Case-insensitive, since the HTML tokenizer is.
std::string escape_raw_text(std::string_view text, std::string_view tag) {
  std::string out(text);
  const std::string needle = "</" + std::string(tag);
  std::string low = lower(out);
  for (size_t p = low.find(needle); p != std::string::npos; p = low.find(needle, p + 3)) {
    out.replace(p, 2, "<\\/");
    low.replace(p, 2, "<\\/");
  }
  return replace_all(std::move(out), "<!--", "<\\!--");
}

std::string asset_text(std::string_view name) {
  auto a = web::find_asset(name);
  return a ? std::string(a->bytes) : std::string();
}

// The report's own style: a paper-like page on screen, A4 in print, tables
// with their numbers aligned on the decimal point (tabular figures,
// right-aligned, same decimals per cell).
constexpr std::string_view kStyle = R"css(
:root { --ink: #1b1f24; --muted: #5a6370; --rule: #c9ced6; --band: #f3f5f8; }
* { box-sizing: border-box; }
body { margin: 0; background: #eceff3; color: var(--ink);
       font: 15px/1.5 "DejaVu Serif", "Liberation Serif", Georgia, serif; }
main { max-width: 60rem; margin: 1.5rem auto; padding: 2rem 3rem; background: #fff;
       box-shadow: 0 1px 4px rgba(0,0,0,.15); }
h1 { font-size: 1.8rem; margin: 0 0 .2rem; line-height: 1.2; }
.subtitle { color: var(--muted); margin: 0 0 1.2rem; font-size: 1.05rem; }
h2 { font-size: 1.3rem; margin: 2.2rem 0 .6rem; padding-bottom: .2rem; border-bottom: 1px solid var(--rule); }
h3 { font-size: 1rem; margin: 1.4rem 0 .3rem; }
.provenance { border-collapse: collapse; font: 13px/1.4 "DejaVu Sans Mono", monospace; margin: 0 0 1rem; }
.provenance th { text-align: left; font-weight: normal; color: var(--muted); padding: 1px 1.2rem 1px 0; vertical-align: top; }
.provenance td { padding: 1px 0; white-space: pre-wrap; word-break: break-all; }
nav.toc { background: var(--band); padding: .6rem 1.2rem; border-left: 3px solid var(--rule); margin: 1rem 0; }
nav.toc h2 { border: 0; margin: .2rem 0; font-size: 1.05rem; }
nav.toc ul { margin: .2rem 0; padding-left: 0; list-style: none; }
nav.toc ul ul { padding-left: 1.4rem; font-size: .9rem; color: var(--muted); }
nav.toc a { color: inherit; text-decoration: none; }
nav.toc a:hover { text-decoration: underline; }
.table-block { margin: 1.2rem 0; overflow-x: auto; }
table.data { border-collapse: collapse; font: 13px/1.35 "DejaVu Sans", "Liberation Sans", sans-serif;
             font-variant-numeric: tabular-nums; border-top: 2px solid var(--ink); border-bottom: 2px solid var(--ink); }
table.data caption { caption-side: top; text-align: left; font: 600 14px/1.4 "DejaVu Serif", serif; padding-bottom: .3rem; }
table.data thead th { border-bottom: 1px solid var(--ink); padding: 4px 10px; text-align: center; vertical-align: bottom; font-weight: 600; }
table.data td { padding: 2px 10px; text-align: left; white-space: nowrap; }
table.data td.num { text-align: right; }
table.data tbody tr:nth-child(even) { background: var(--band); }
.note { font-size: 13px; color: var(--muted); margin: .3rem 0 0; }
figure.figure { margin: 1.6rem 0; break-inside: avoid; }
figure.figure .figure-title { font: 600 14px/1.4 "DejaVu Serif", serif; margin-bottom: .3rem; }
figure.figure .plot { min-height: 120px; }
figure.figure figcaption { font-size: 13px; color: var(--muted); margin-top: .3rem; }
.figure-error { border: 2px solid #b00020; color: #b00020; background: #fff3f4; padding: .8rem 1rem;
                font: 14px/1.4 "DejaVu Sans", sans-serif; }
.uplot { font-family: "DejaVu Sans", "Liberation Sans", sans-serif; }
.uplot .u-title { display: none; }
.uplot .u-legend { font-size: 12px; }
@page { size: A4; margin: 16mm 14mm; }
@media print {
  body { background: #fff; font-size: 10.5pt; }
  main { max-width: none; margin: 0; padding: 0; box-shadow: none; }
  h2 { break-after: avoid; }
  .table-block, figure.figure, tr { break-inside: avoid; }
  table.data tbody tr:nth-child(even) { background: #f3f5f8; -webkit-print-color-adjust: exact; print-color-adjust: exact; }
  nav.toc { break-after: page; }
  a { color: inherit; text-decoration: none; }
  .uplot .u-legend .u-value { display: none; }
}
)css";

std::string anchor(std::string_view kind, std::string_view id) { return escape_html(std::string(kind) + "-" + std::string(id)); }

void render_table(std::string& h, const Table& t) {
  h += "<div class=\"table-block\" id=\"" + anchor("table", t.id) + "\" data-table-id=\"" + escape_html(t.id) + "\">\n";
  h += "<table class=\"data\">\n<caption>" + escape_html(t.title) + "</caption>\n<thead><tr>";
  for (const auto& c : t.columns) h += "<th scope=\"col\">" + escape_html(c) + "</th>";
  h += "</tr></thead>\n<tbody>\n";
  for (const auto& row : t.rows) {
    h += "<tr>";
    for (const auto& c : row) {
      const bool num = cell_is_number(c);
      h += num ? "<td class=\"num\">" : "<td>";
      h += escape_html(cell_text(c));
      h += "</td>";
    }
    h += "</tr>\n";
  }
  h += "</tbody>\n</table>\n";
  if (!t.caption.empty()) h += "<p class=\"note\">" + escape_html(t.caption) + "</p>\n";
  h += "</div>\n";
}

void render_figure(std::string& h, const Figure& f) {
  h += "<figure class=\"figure\" id=\"" + anchor("figure", f.id) + "\" data-figure-id=\"" + escape_html(f.id) + "\">\n";
  h += "<div class=\"figure-title\">" + escape_html(f.title) + "</div>\n";
  // report.js draws here; without it (or without a browser) the reader sees why.
  h += "<div class=\"plot\"><noscript><div class=\"figure-error\">This figure is drawn by JavaScript, which is disabled.</div></noscript></div>\n";
  if (!f.caption.empty()) h += "<figcaption>" + escape_html(f.caption) + "</figcaption>\n";
  h += "</figure>\n";
}

void render_toc(std::string& h, const Document& d) {
  // Lists without numbers: the titles carry the thesis's own numbering.
  h += "<nav class=\"toc\">\n<h2>Contents</h2>\n<ul>\n";
  for (const auto& s : d.sections) {
    h += "<li><a href=\"#" + anchor("section", s.id) + "\">" + escape_html(s.title) + "</a>";
    std::string sub;
    for (const auto& b : s.blocks) {
      if (const auto* t = std::get_if<Table>(&b))
        sub += "<li><a href=\"#" + anchor("table", t->id) + "\">" + escape_html(t->title) + "</a></li>\n";
      else if (const auto* f = std::get_if<Figure>(&b))
        sub += "<li><a href=\"#" + anchor("figure", f->id) + "\">" + escape_html(f->title) + "</a></li>\n";
    }
    if (!sub.empty()) h += "\n<ul>\n" + sub + "</ul>\n";
    h += "</li>\n";
  }
  h += "</ul>\n</nav>\n";
}

// RFC 4180 §2.6–2.7: a field with a comma, quote, CR or LF is quoted and its
// quotes doubled.
std::string csv_field(std::string_view s) {
  if (s.find_first_of(",\"\r\n") == std::string_view::npos) return std::string(s);
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += "\"\"";
    else out += c;
  }
  return out + "\"";
}

// Full precision: the shortest text that reads back to the same double
// (fmt's "{}"), whatever decimals the HTML shows. A missing number is an
// empty field.
std::string csv_cell(const Cell& c) {
  if (const auto* s = std::get_if<std::string>(&c.value)) return csv_field(*s);
  const double v = std::get<double>(c.value);
  return std::isfinite(v) ? fmt::format("{}", v) : std::string();
}

// A table id becomes a file name: nothing that leaves DIR or hides the file.
bool safe_file_stem(std::string_view id) {
  if (id.empty() || id.front() == '.') return false;
  for (char c : id) {
    const auto u = static_cast<unsigned char>(c);
    if (!(std::isalnum(u) || c == '-' || c == '_' || c == '.')) return false;
  }
  return true;
}

}  // namespace

nlohmann::json to_json(const Document& document) {
  json provenance = json::array();
  for (const auto& [k, v] : document.provenance) provenance.push_back({{"key", k}, {"value", v}});
  json sections = json::array();
  for (const auto& s : document.sections) {
    json blocks = json::array();
    for (const auto& b : s.blocks) {
      if (const auto* p = std::get_if<Paragraph>(&b)) blocks.push_back({{"type", "paragraph"}, {"text", p->text}});
      else if (const auto* t = std::get_if<Table>(&b)) blocks.push_back(table_json(*t));
      else blocks.push_back(figure_json(std::get<Figure>(b)));
    }
    sections.push_back({{"id", s.id}, {"title", s.title}, {"blocks", std::move(blocks)}});
  }
  return {{"title", document.title},
          {"subtitle", document.subtitle},
          {"provenance", std::move(provenance)},
          {"sections", std::move(sections)}};
}

std::string render_html(const Document& document) {
  std::string h;
  h.reserve(1 << 16);
  h += "<!doctype html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  h += "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
  // Belt and braces for "opens offline": the page itself forbids every fetch
  // (CSP: inline script and style only, images only from data: for the
  // canvases' exports, no connections).
  h += "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; script-src 'unsafe-inline'; "
       "style-src 'unsafe-inline'; img-src data:; font-src 'none'; connect-src 'none'\">\n";
  h += "<title>" + escape_html(document.title) + "</title>\n";
  h += "<style>\n" + escape_raw_text(asset_text("uPlot.min.css"), "style") + "\n</style>\n";
  h += "<style>" + std::string(kStyle) + "</style>\n";
  h += "</head>\n<body>\n<main>\n";
  h += "<header>\n<h1>" + escape_html(document.title) + "</h1>\n";
  if (!document.subtitle.empty()) h += "<p class=\"subtitle\">" + escape_html(document.subtitle) + "</p>\n";
  if (!document.provenance.empty()) {
    h += "<table class=\"provenance\" aria-label=\"provenance\">\n";
    for (const auto& [k, v] : document.provenance)
      h += "<tr><th scope=\"row\">" + escape_html(k) + "</th><td>" + escape_html(v) + "</td></tr>\n";
    h += "</table>\n";
  }
  h += "</header>\n";
  render_toc(h, document);
  for (const auto& s : document.sections) {
    h += "<section id=\"" + anchor("section", s.id) + "\">\n<h2>" + escape_html(s.title) + "</h2>\n";
    for (const auto& b : s.blocks) {
      if (const auto* p = std::get_if<Paragraph>(&b)) h += "<p>" + escape_html(p->text) + "</p>\n";
      else if (const auto* t = std::get_if<Table>(&b)) render_table(h, *t);
      else render_figure(h, std::get<Figure>(b));
    }
    h += "</section>\n";
  }
  h += "</main>\n";
  h += "<script type=\"application/json\" id=\"imulab-report-data\">" +
       escape_json_for_script(to_json(document).dump(-1, ' ', false, json::error_handler_t::replace)) +
       "</script>\n";
  const std::string js = asset_text("report.js");
  if (js.empty())
    h += "<div class=\"figure-error\">This program was built without its report.js bundle: figures cannot be drawn.</div>\n";
  else
    h += "<script>\n" + escape_raw_text(js, "script") + "\n</script>\n";
  h += "</body>\n</html>\n";
  return h;
}

Result<void> write_table_csvs(const Document& document, const std::filesystem::path& dir) {
  std::set<std::string> seen;
  for (const auto& s : document.sections) {
    for (const auto& b : s.blocks) {
      const auto* t = std::get_if<Table>(&b);
      if (!t) continue;
      if (!safe_file_stem(t->id))
        return make_error(ErrorKind::InvalidArgument,
                          fmt::format("table id \"{}\" cannot be a file name (letters, digits, - _ . only)", t->id));
      if (!seen.insert(t->id).second)
        return make_error(ErrorKind::InvalidArgument, fmt::format("two tables have the id \"{}\"", t->id));
      const auto path = dir / (t->id + ".csv");
      std::ofstream out(path, std::ios::binary | std::ios::trunc);
      if (!out) {
        const int e = errno;
        return make_error(ErrorKind::Io, "cannot write the table's CSV", e).with_device(path.string());
      }
      std::string text;
      for (size_t i = 0; i < t->columns.size(); ++i) text += (i ? "," : "") + csv_field(t->columns[i]);
      text += "\r\n";
      for (const auto& row : t->rows) {
        for (size_t i = 0; i < row.size(); ++i) text += (i ? "," : "") + csv_cell(row[i]);
        text += "\r\n";
      }
      out << text;
      out.flush();
      if (!out) {
        const int e = errno;
        return make_error(ErrorKind::Io, "cannot write the table's CSV", e).with_device(path.string());
      }
    }
  }
  return {};
}

}  // namespace imulab::report
