#include "record/rotating_writer.hpp"

#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <system_error>

namespace imulab::record {
namespace {

namespace fs = std::filesystem;

constexpr size_t kNumberDigits = 6;
constexpr size_t kStampChars = 16;  // YYYYMMDDTHHMMSSZ

struct BaseName {
  fs::path dir;
  std::string stem;
  std::string ext;  // with its dot, or ""
};

BaseName split_base(const std::string& base) {
  const fs::path p(base);
  BaseName b;
  b.dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  b.stem = p.stem().string();
  b.ext = p.extension().string();
  return b;
}

std::string utc_stamp(int64_t utc_ns) {
  const time_t secs = static_cast<time_t>(utc_ns / 1'000'000'000);
  tm t{};
  gmtime_r(&secs, &t);
  char buf[80];
  std::snprintf(buf, sizeof buf, "%04d%02d%02dT%02d%02d%02dZ", t.tm_year + 1900, t.tm_mon + 1, t.tm_mday, t.tm_hour,
                t.tm_min, t.tm_sec);
  return buf;
}

bool all_digits(std::string_view s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

// The part number when `name` is STEM.NNNNNN.YYYYMMDDTHHMMSSZ.EXT.
std::optional<uint64_t> part_number(const std::string& name, const BaseName& b) {
  if (name.size() < b.stem.size() + 1 + kNumberDigits + 1 + kStampChars + b.ext.size()) return std::nullopt;
  if (name.compare(0, b.stem.size(), b.stem) != 0 || name[b.stem.size()] != '.') return std::nullopt;
  if (name.compare(name.size() - b.ext.size(), b.ext.size(), b.ext) != 0) return std::nullopt;
  const std::string_view middle(name.data() + b.stem.size() + 1, name.size() - b.stem.size() - 1 - b.ext.size());
  const size_t dot = middle.find('.');
  if (dot == std::string_view::npos || dot < kNumberDigits || middle.size() - dot - 1 != kStampChars)
    return std::nullopt;
  const std::string_view number = middle.substr(0, dot), stamp = middle.substr(dot + 1);
  if (!all_digits(number) || number.size() > 18) return std::nullopt;
  if (!all_digits(stamp.substr(0, 8)) || stamp[8] != 'T' || !all_digits(stamp.substr(9, 6)) || stamp[15] != 'Z')
    return std::nullopt;
  return std::stoull(std::string(number));
}

int64_t realtime_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return int64_t(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

}  // namespace

std::string part_path(const std::string& base, uint64_t number, int64_t utc_ns) {
  const BaseName b = split_base(base);
  char digits[32];
  std::snprintf(digits, sizeof digits, "%0*llu", static_cast<int>(kNumberDigits),
                static_cast<unsigned long long>(number));
  const std::string name = b.stem + "." + digits + "." + utc_stamp(utc_ns) + b.ext;
  return fs::path(base).has_parent_path() ? (b.dir / name).string() : name;
}

Result<std::vector<PartFile>> list_parts(const std::string& base) {
  const BaseName b = split_base(base);
  std::error_code ec;
  fs::directory_iterator it(b.dir, ec);
  if (ec) return make_error(ErrorKind::Io, "cannot list the recording's directory", ec.value()).with_device(b.dir.string());
  std::vector<PartFile> parts;
  for (const auto& entry : it) {
    const std::string name = entry.path().filename().string();
    const auto number = part_number(name, b);
    if (!number) continue;
    std::error_code size_ec;
    if (!entry.is_regular_file(size_ec)) continue;
    const uint64_t bytes = entry.file_size(size_ec);
    const std::string path = fs::path(base).has_parent_path() ? entry.path().string() : name;
    parts.push_back({path, *number, size_ec ? 0 : bytes});
  }
  std::sort(parts.begin(), parts.end(), [](const PartFile& a, const PartFile& c) { return a.number < c.number; });
  return parts;
}

Result<std::unique_ptr<RotatingWriter>> RotatingWriter::create(const std::string& base, const Header& header,
                                                               RotationOptions rotation, WriterOptions options,
                                                               Events events, UtcNow utc_now) {
  if (!utc_now) utc_now = realtime_ns;
  // Parts never replace a file: each gets a number past every one in DIR.
  options.overwrite = false;
  std::unique_ptr<RotatingWriter> w(
      new RotatingWriter(base, header, rotation, options, std::move(events), std::move(utc_now)));
  IMULAB_TRY_ASSIGN(const std::vector<PartFile> existing, list_parts(base));
  const uint64_t first = existing.empty() ? 1 : existing.back().number + 1;
  IMULAB_TRY(w->start_part(first));
  w->apply_retention();
  return w;
}

Status RotatingWriter::start_part(uint64_t number) {
  Header h = header_;
  h.extra.emplace_back("rotation_part", std::to_string(number));
  h.extra.emplace_back("rotation_previous",
                       parts_.empty() ? std::string() : fs::path(parts_.back()).filename().string());
  const std::string path = part_path(base_, number, utc_now_());
  IMULAB_TRY_ASSIGN(current_, RecordingWriter::create(path, h, options_));
  number_ = number;
  part_samples_ = 0;
  parts_.push_back(path);
  if (events_) events_({Event::Kind::Started, path, {}});
  return {};
}

Status RotatingWriter::rotate() {
  IMULAB_TRY(current_->close());
  IMULAB_TRY(start_part(number_ + 1));
  apply_retention();
  return {};
}

void RotatingWriter::apply_retention() {
  if (rotation_.keep_parts == 0 && rotation_.keep_bytes == 0) return;
  auto listed = list_parts(base_);
  if (!listed) {
    if (events_) events_({Event::Kind::DeleteFailed, base_, listed.error().to_string()});
    return;
  }
  std::vector<PartFile> older;
  uint64_t current_bytes = current_->written_bytes();
  for (const auto& p : *listed)
    if (p.number < number_) older.push_back(p);  // a higher number is not this writer's: left alone
  uint64_t count = older.size() + 1;
  const uint64_t reserve = std::max(rotation_.max_part_bytes, current_bytes);
  uint64_t total = reserve;
  for (const auto& p : older) total += p.bytes;
  for (const auto& p : older) {
    const bool over = (rotation_.keep_parts != 0 && count > rotation_.keep_parts) ||
                      (rotation_.keep_bytes != 0 && total > rotation_.keep_bytes);
    if (!over) break;
    if (::unlink(p.path.c_str()) != 0) {
      if (events_)
        events_({Event::Kind::DeleteFailed, p.path,
                 make_error(ErrorKind::Io, "cannot delete the old part", errno).with_device(p.path).to_string()});
      continue;
    }
    --count;
    total -= p.bytes;
    if (events_) events_({Event::Kind::Deleted, p.path, {}});
  }
}

Status RotatingWriter::append(const SampleRecord& s) {
  if (current_->closed()) return make_error(ErrorKind::InvalidArgument, "append after close").with_device(base_);
  if (part_samples_ > 0) {
    const bool full_bytes = rotation_.max_part_bytes != 0 && current_->written_bytes() >= rotation_.max_part_bytes;
    const bool full_time = boundary_ && s.sample.t >= *boundary_;
    if (full_bytes || full_time) IMULAB_TRY(rotate());
  }
  if (rotation_.max_part_span.count() > 0) {
    if (!boundary_) boundary_ = s.sample.t + rotation_.max_part_span;
    while (s.sample.t >= *boundary_) *boundary_ += rotation_.max_part_span;
  }
  IMULAB_TRY(current_->append(s));
  ++part_samples_;
  ++samples_;
  return {};
}

Status RotatingWriter::flush() { return current_->flush(); }

Status RotatingWriter::close() { return current_->close(); }

}  // namespace imulab::record
