#pragma once
// Whole-file reads for inputs, with the one-line errors of common/error.h.
#include <string>

namespace sonar {

// Why `path` cannot be read as an input file: "is a directory" or "is not a
// regular file (a FIFO, socket or device)", whose reads would never end; ""
// for a regular file or a path that does not exist (opening it says why).
std::string irregular_file_reason(const std::string& path);

// The bytes of `path`. Throws InputError(path, "", ...) when it is a folder
// ("is a directory, not a <what>") or not a regular file, cannot be opened (with the system's
// reason) or cannot be read.
std::string read_input_file(const std::string& path, const std::string& what);

}  // namespace sonar
