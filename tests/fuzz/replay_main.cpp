// Replays inputs through a fuzz target without libFuzzer (any compiler):
//   replay_<target> FILE|FOLDER...
// Every file is one input (folders: their files but hidden ones, sorted by
// name). An input beside which lies NAME.expect must have the outcome that
// file states: the word "accepted", or text the error message must contain.
// Exit 1 when an input ends in an exception other than the project's
// located errors or does not have its expected outcome; a crash ends the
// program (the input it was replaying is the last one printed).
#include <algorithm>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "fuzz_target.h"

namespace fs = std::filesystem;

namespace {

std::string file_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string trimmed(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ')) s.pop_back();
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<fs::path> inputs;
  for (int i = 1; i < argc; ++i) {
    const fs::path arg = argv[i];
    if (fs::is_directory(arg)) {
      std::vector<fs::path> files;
      for (const auto& e : fs::directory_iterator(arg))
        if (e.is_regular_file() && e.path().extension() != ".expect" && e.path().filename().string()[0] != '.')
          files.push_back(e.path());
      std::sort(files.begin(), files.end());
      inputs.insert(inputs.end(), files.begin(), files.end());
    } else {
      inputs.push_back(arg);
    }
  }
  if (inputs.empty()) {
    std::fprintf(stderr, "usage: %s FILE|FOLDER... (no input given or found)\n", argv[0]);
    return 1;
  }
  int failures = 0, accepted = 0, escaped = 0;
  for (const fs::path& input : inputs) {
    std::printf("%s: ", input.c_str());
    std::fflush(stdout);
    std::string outcome;
    try {
      outcome = sonar::fuzz::fuzz_input(file_bytes(input));
    } catch (const std::exception& e) {
      std::printf("FAILED: an exception escaped: %s\n", e.what());
      ++failures;
      ++escaped;
      continue;
    }
    std::printf("%s\n", outcome.empty() ? "accepted" : outcome.c_str());
    if (outcome.empty()) ++accepted;
    fs::path expect_file = input;
    expect_file += ".expect";
    if (fs::exists(expect_file)) {
      const std::string expected = trimmed(file_bytes(expect_file));
      const bool ok = expected == "accepted" ? outcome.empty() : !outcome.empty() && outcome.find(expected) != std::string::npos;
      if (!ok) {
        std::printf("  FAILED: expected %s%s\n", expected == "accepted" ? "" : "an error containing ", expected.c_str());
        ++failures;
      }
    }
  }
  std::printf("%zu inputs: %d accepted, %zu refused with a located error, %d failed\n", inputs.size(), accepted,
              inputs.size() - accepted - escaped, failures);
  return failures == 0 ? 0 : 1;
}
