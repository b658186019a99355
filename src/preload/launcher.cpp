#include "preload/launcher.hpp"

#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#ifndef IMULAB_PRELOAD_BUILD_PATH
#define IMULAB_PRELOAD_BUILD_PATH ""
#endif

namespace imulab::preload {
namespace {

constexpr const char* kLibraryName = "libimulab_preload.so";

bool is_readable_file(const std::string& path) { return !path.empty() && ::access(path.c_str(), R_OK) == 0; }

std::string directory_of(const std::string& path) {
  const size_t slash = path.rfind('/');
  if (slash == std::string::npos) return ".";
  return slash == 0 ? "/" : path.substr(0, slash);
}

// The running program's directory: /proc/self/exe, or argv0 when that
// cannot be read and argv0 holds a path (not a bare name found via PATH).
std::string program_directory(const std::string& argv0) {
  char buf[PATH_MAX];
  const ssize_t n = ::readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n > 0) {
    buf[n] = '\0';
    return directory_of(buf);
  }
  if (argv0.find('/') != std::string::npos) return directory_of(argv0);
  return {};
}

// ld.so splits LD_PRELOAD at spaces and colons, with no escape.
bool fits_ld_preload(const std::string& path) { return path.find_first_of(": ") == std::string::npos; }

}  // namespace

Result<std::string> find_preload_library(const std::string& argv0) {
  if (const char* env = std::getenv("IMULAB_PRELOAD_LIB"); env != nullptr && *env != '\0') {
    if (is_readable_file(env)) return std::string(env);
    const int err = errno;
    Error e = make_error(ErrorKind::Io, std::string("IMULAB_PRELOAD_LIB names no readable file: ") + env, err);
    e.device = kLibraryName;
    return e;
  }
  std::vector<std::string> tried{"IMULAB_PRELOAD_LIB (not set)"};
  if (const std::string dir = program_directory(argv0); !dir.empty()) {
    const std::string installed = dir + "/../lib/imulab/" + kLibraryName;
    if (is_readable_file(installed)) return installed;
    tried.push_back(installed);
  } else {
    tried.push_back("<program directory>/../lib/imulab/ (neither /proc/self/exe nor argv[0] gives it)");
  }
  const std::string build_tree = IMULAB_PRELOAD_BUILD_PATH;
  if (!build_tree.empty()) {
    if (is_readable_file(build_tree)) return build_tree;
    tried.push_back(build_tree);
  }
  std::string message = "cannot find the preload library; tried: ";
  for (size_t i = 0; i < tried.size(); ++i) message += (i ? ", " : "") + tried[i];
  Error e = make_error(ErrorKind::Io, message, ENOENT);
  e.device = kLibraryName;
  return e;
}

int run_emulated(const std::vector<std::string>& command, const std::string& config_toml,
                 const std::string& preload_path) {
  if (command.empty()) {
    std::fprintf(stderr, "imulab emulate: no command to run\n");
    return 127;
  }
  // Absolute, because the child may chdir() before it execs its own
  // children, which inherit LD_PRELOAD.
  std::string library = preload_path;
  if (char resolved[PATH_MAX]; ::realpath(preload_path.c_str(), resolved) != nullptr) library = resolved;
  if (!fits_ld_preload(library)) {
    std::fprintf(stderr, "imulab emulate: the preload library path '%s' contains a space or colon, which LD_PRELOAD "
                 "cannot hold\n", library.c_str());
    return 127;
  }
  std::string preload = library;
  // A sanitized build's library needs the sanitizer's runtime loaded before
  // libc, that is first in LD_PRELOAD (cmake/Sanitizers.cmake).
  if (const std::string runtime = IMULAB_SANITIZER_RUNTIME; !runtime.empty()) preload = runtime + ":" + preload;
  if (const char* existing = std::getenv("LD_PRELOAD"); existing != nullptr && *existing != '\0')
    preload += std::string(":") + existing;
  if (::setenv("LD_PRELOAD", preload.c_str(), 1) != 0 ||
      ::setenv("IMULAB_EMULATE_CONFIG", config_toml.c_str(), 1) != 0) {
    const int err = errno;
    std::fprintf(stderr, "imulab emulate: cannot set the environment for '%s': %s (errno %d)\n", command[0].c_str(),
                 std::strerror(err), err);
    return 127;
  }
  std::vector<char*> argv;
  argv.reserve(command.size() + 1);
  for (const std::string& a : command) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  ::execvp(argv[0], argv.data());
  const int err = errno;
  std::fprintf(stderr, "imulab emulate: cannot run '%s': %s (errno %d)\n", command[0].c_str(), std::strerror(err),
               err);
  return (err == ENOENT || err == ENOTDIR) ? 127 : 126;
}

}  // namespace imulab::preload
