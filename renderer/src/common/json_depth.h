#pragma once
// JSON nested deeper than any input of the project needs is refused before
// it is parsed: parsers, printers and destructors of JSON trees recurse once
// per level, and a file of 200 000 '[' overflows the stack.
#include <cstddef>
#include <string>
#include <string_view>

namespace sonar {

// Deeper than every sonar description and glTF file the project reads or
// writes (the deepest are glTF extras of a few levels).
constexpr std::size_t kMaxJsonDepth = 256;

// Throws InputError(file, "<where>line L, column C", ...) at the first
// bracket that opens level kMaxJsonDepth + 1; `where` prefixes the location
// (e.g. "GLB chunk 0, "). Brackets inside strings do not count.
void check_json_depth(std::string_view text, const std::string& file, const std::string& where = "");

}  // namespace sonar
