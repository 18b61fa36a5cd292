#pragma once
// Where a program finds its data (the presets, the class catalogue): named by
// an environment variable, else installed beside the program, else in the
// source tree it was built from.
#include <string>

namespace sonar {

// $`env` when set and not empty; else, when `installed` (a path relative to
// the program's folder, e.g. "../share/sonarsim/presets") names an existing
// file or folder, that (normalised); else `source`.
std::string data_path(const char* env, const char* installed, const std::string& source);

}  // namespace sonar
