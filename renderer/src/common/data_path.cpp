#include "common/data_path.h"

#include <cstdlib>
#include <filesystem>

namespace sonar {

std::string data_path(const char* env, const char* installed, const std::string& source) {
  const char* value = std::getenv(env);
  if (value && *value) return value;
  if (installed && *installed) {
    // An installed program: the data installed beside it (any prefix).
    std::error_code ec;
    const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
    if (!ec) {
      const std::filesystem::path p = exe.parent_path() / installed;
      if (std::filesystem::exists(p, ec)) return p.lexically_normal().string();
    }
  }
  return source;
}

}  // namespace sonar
