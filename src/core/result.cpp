#include "core/result.hpp"

#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace imulab {

const char* to_string(ErrorKind kind) {
  switch (kind) {
    case ErrorKind::Io: return "I/O error";
    case ErrorKind::Nack: return "no acknowledge";
    case ErrorKind::Timeout: return "timeout";
    case ErrorKind::WrongId: return "wrong ID";
    case ErrorKind::NotReady: return "not ready";
    case ErrorKind::ConfigMismatch: return "configuration mismatch";
    case ErrorKind::InvalidArgument: return "invalid argument";
    case ErrorKind::Parse: return "parse error";
    case ErrorKind::Unsupported: return "unsupported";
  }
  return "error";
}

namespace {

// An error is one line (issue 9), but messages quote what was read: a TOML
// value, a CSV field, a command-line argument, which may hold a line break
// or another control character. Those are shown escaped, C-style.
std::string one_line(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '\n') out += "\\n";
    else if (c == '\r') out += "\\r";
    else if (c == '\t') out += "\\t";
    else if (u < 0x20 || u == 0x7F) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02X", u);
      out += buf;
    } else out += c;
  }
  return out;
}

}  // namespace

std::string Error::to_string() const {
  std::string out;
  if (!device.empty()) out += device;
  if (reg) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%sregister 0x%02X", out.empty() ? "" : " ", *reg);
    out += buf;
    if (!reg_name.empty()) out += " (" + reg_name + ")";
  }
  if (!out.empty()) out += ": ";
  out += imulab::to_string(kind);
  if (!message.empty()) out += ": " + message;
  if (errno_value != 0) {
    out += " (errno " + std::to_string(errno_value) + " " + std::strerror(errno_value) + ")";
  }
  return one_line(out);
}

Error make_error(ErrorKind kind, std::string message, int errno_value) {
  Error e;
  e.kind = kind;
  e.message = std::move(message);
  e.errno_value = errno_value;
  return e;
}

void fail_value_of_error(const Error& e) {
  std::fprintf(stderr, "imulab: internal error: value() of a failed result: %s\n",
               e.to_string().c_str());
  std::abort();
}

}  // namespace imulab
