// imulab_test_touch_memory MIB: writes one byte in every page of MIB MiB of
// fresh anonymous memory, so that its peak resident set is MIB MiB plus
// the few pages of the program itself: a child of known peak memory for
// test_run_command.
#include <sys/mman.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>

int main(int argc, char** argv) {
  char* end = nullptr;
  const long mib = argc == 2 ? std::strtol(argv[1], &end, 10) : -1;
  if (argc != 2 || *end != '\0' || mib < 0) {
    std::fprintf(stderr, "usage: %s MIB\n", argv[0]);
    return 2;
  }
  const size_t bytes = static_cast<size_t>(mib) << 20;
  if (bytes == 0) return 0;
  void* p = mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (p == MAP_FAILED) {
    std::perror("mmap");
    return 1;
  }
  const size_t page = static_cast<size_t>(sysconf(_SC_PAGESIZE));
  auto* bytes_p = static_cast<volatile char*>(p);
  for (size_t i = 0; i < bytes; i += page) bytes_p[i] = 1;
  return 0;
}
