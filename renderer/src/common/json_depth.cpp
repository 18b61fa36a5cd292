#include "common/json_depth.h"

#include "common/error.h"

namespace sonar {

void check_json_depth(std::string_view text, const std::string& file, const std::string& where) {
  std::size_t depth = 0, line = 1, line_start = 0;
  bool in_string = false, escaped = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (escaped) escaped = false;
      else if (c == '\\') escaped = true;
      else if (c == '"') in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > kMaxJsonDepth)
        throw InputError(file, where + "line " + std::to_string(line) + ", column " + std::to_string(i - line_start + 1),
                         "JSON nested deeper than " + std::to_string(kMaxJsonDepth) + " levels");
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
    if (c == '\n') {
      ++line;
      line_start = i + 1;
    }
  }
}

}  // namespace sonar
