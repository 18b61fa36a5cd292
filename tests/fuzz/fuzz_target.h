#pragma once
// A fuzz target: one input of one format read by the project's own reading
// code, the way sonar-render reads it, and what follows from it.
//
// Each target defines fuzz_input(). It returns "" when the input was
// accepted, or the one-line message of the InputError the project threw for
// it (a malformed input is a normal outcome). Anything else is a finding: a
// crash or sanitizer report, an exception of any other type (std::bad_alloc,
// std::out_of_range, ...) escaping, a broken invariant (fuzz_check), a hang.
//
// Built two ways from the same source: with libFuzzer (fuzz_main.cpp,
// SONAR_BUILD_FUZZERS=ON with clang) and as a program replaying files
// (replay_main.cpp, any compiler; ctest runs it on the corpus).
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace sonar::fuzz {

std::string fuzz_input(std::string_view data);

// Prints "fuzz invariant broken: <what>" and aborts (a finding).
[[noreturn]] void fuzz_failure(const std::string& what);
inline void fuzz_check(bool ok, const std::string& what) {
  if (!ok) fuzz_failure(what);
}

// A folder of this process's own under the system's temp folder, emptied
// by clear_work_dir() before each input and removed at exit.
const std::filesystem::path& work_dir();
void clear_work_dir();
// Writes `bytes` to work_dir()/name and returns its path.
std::string write_work_file(const std::string& name, std::string_view bytes);

// Runs `read` and turns the project's located errors into their message.
template <class F>
std::string outcome_of(F&& read);

}  // namespace sonar::fuzz

#include "common/error.h"

template <class F>
std::string sonar::fuzz::outcome_of(F&& read) {
  try {
    read();
    return "";
  } catch (const sonar::InputError& e) {
    const std::string what = e.what();
    fuzz_check(!what.empty() && what.find('\n') == std::string::npos, "InputError not one line: " + what);
    return what;
  }
}
