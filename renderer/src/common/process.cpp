#include "common/process.h"

#include <malloc.h>

#include <cstdio>
#include <exception>
#include <new>
#include <string>

#include "common/log.h"

namespace sonar {

void configure_allocator_for_frame_loops() {
#if defined(__GLIBC__)
  mallopt(M_TRIM_THRESHOLD, 64 << 20);
  mallopt(M_MMAP_THRESHOLD, 16 << 20);
#endif
}

int run_program(const char* name, int argc, char** argv, int (*run)(int, char**)) {
  configure_allocator_for_frame_loops();
  const std::string program = name;
  set_log_sink([program](LogLevel level, const std::string& m) {
    std::fprintf(stderr, "%s: %s%s\n", program.c_str(),
                 level == LogLevel::Warning ? "warning: " : level == LogLevel::Error ? "error: " : "", m.c_str());
  });
  try {
    return run(argc, argv);
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "%s: error: out of memory\n", name);
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: error: %s\n", name, e.what());
    return 1;
  }
}

}  // namespace sonar
