// A fresh directory for one test (unique to the process, so parallel test
// binaries never share one), removed with everything in it at the end.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <system_error>

namespace imulab::testing {

class ScratchDir {
 public:
  explicit ScratchDir(const std::string& name)
      : path_(::testing::TempDir() + "/" + name + "." + std::to_string(::getpid())) {
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::string& path() const { return path_; }
  operator const std::string&() const { return path_; }  // NOLINT: a path where a string is wanted
  std::string operator+(const std::string& rest) const { return path_ + rest; }

 private:
  std::string path_;
};

}  // namespace imulab::testing
