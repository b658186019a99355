#include "core/number_list.hpp"

#include <charconv>
#include <cmath>
#include <system_error>

namespace imulab {

namespace {

std::string_view trim(std::string_view s) {
  const auto blank = [](char c) { return c == ' ' || c == '\t'; };
  while (!s.empty() && blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && blank(s.back())) s.remove_suffix(1);
  return s;
}

// from_chars takes no leading '+' (it reads what strtod's "C" locale
// writes); a person may type one.
std::string_view unsigned_plus(std::string_view s) {
  if (s.size() > 1 && s.front() == '+' && s[1] != '-' && s[1] != '+') s.remove_prefix(1);
  return s;
}

}  // namespace

std::vector<std::string_view> split_fields(std::string_view text, char delimiter) {
  std::vector<std::string_view> out;
  size_t from = 0;
  while (true) {
    const size_t at = text.find(delimiter, from);
    out.push_back(trim(text.substr(from, at == std::string_view::npos ? std::string_view::npos : at - from)));
    if (at == std::string_view::npos) return out;
    from = at + 1;
  }
}

std::optional<double> parse_finite_number(std::string_view field) {
  field = unsigned_plus(field);
  if (field.empty()) return std::nullopt;
  double v = 0.0;
  // std::chars_format::general: fixed or scientific, never hex (no "0x").
  const auto [end, ec] = std::from_chars(field.data(), field.data() + field.size(), v);
  if (ec != std::errc() || end != field.data() + field.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::optional<int64_t> parse_integer(std::string_view field) {
  field = unsigned_plus(field);
  if (field.empty()) return std::nullopt;
  int64_t v = 0;
  const auto [end, ec] = std::from_chars(field.data(), field.data() + field.size(), v);
  if (ec != std::errc() || end != field.data() + field.size()) return std::nullopt;
  return v;
}

std::optional<std::vector<double>> parse_number_list(std::string_view text, char delimiter) {
  std::vector<double> out;
  for (const std::string_view f : split_fields(text, delimiter)) {
    const auto v = parse_finite_number(f);
    if (!v) return std::nullopt;
    out.push_back(*v);
  }
  return out;
}

}  // namespace imulab
