// Shared by the libFuzzer harnesses (fuzz/README.md): what every parser owes
// a bad input besides not crashing, issue 9's "every bad input a clear
// error": a failure is an Error with a message on one line.
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "core/result.hpp"

namespace imulab::fuzz {

inline std::string text(const uint8_t* data, size_t size) { return std::string(reinterpret_cast<const char*>(data), size); }

// Aborts (a finding for libFuzzer) when an error would print as nothing or
// as several lines. The message may quote the input, so only the line
// breaks are checked, not the content.
inline void check_clear(const Error& e) {
  const std::string s = e.to_string();
  if (e.message.empty() || s.find('\n') != std::string::npos || s.find('\r') != std::string::npos) {
    std::fprintf(stderr, "fuzz: unclear error: [%s]\n", s.c_str());
    std::abort();
  }
}

template <typename R>
void check_result(const R& r) {
  if (!r) check_clear(r.error());
}

}  // namespace imulab::fuzz
