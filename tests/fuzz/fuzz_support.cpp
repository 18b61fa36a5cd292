#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <unistd.h>

#include "fuzz_target.h"

namespace sonar::fuzz {

namespace fs = std::filesystem;

void fuzz_failure(const std::string& what) {
  std::fprintf(stderr, "fuzz invariant broken: %s\n", what.c_str());
  std::fflush(stderr);
  std::abort();
}

namespace {

struct WorkDir {
  fs::path path;
  WorkDir() {
    std::string templ = (fs::temp_directory_path() / "sonar_fuzz_XXXXXX").string();
    if (!::mkdtemp(templ.data())) fuzz_failure("cannot create a temp folder under " + fs::temp_directory_path().string());
    path = templ;
  }
  ~WorkDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

WorkDir& the_work_dir() {
  static WorkDir dir;
  return dir;
}

}  // namespace

const fs::path& work_dir() { return the_work_dir().path; }

void clear_work_dir() {
  for (const auto& entry : fs::directory_iterator(work_dir())) fs::remove_all(entry.path());
}

std::string write_work_file(const std::string& name, std::string_view bytes) {
  const fs::path p = work_dir() / name;
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) fuzz_failure("cannot write " + p.string());
  return p.string();
}

}  // namespace sonar::fuzz
