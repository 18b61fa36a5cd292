#pragma once
// Errors about inputs carry their location: "file: where: what".
#include <stdexcept>
#include <string>

namespace sonar {

// Thrown for any malformed input (scene, poses, sonar description, command
// line value). what() is one line: "<file>: <location>: <message>", where the
// location is a line number ("line 12"), a JSON field ("field beams"), or a
// glTF element ("accessors[3]"). Empty parts are left out.
class InputError : public std::runtime_error {
 public:
  InputError(const std::string& file, const std::string& location, const std::string& message)
      : std::runtime_error(compose(file, location, message)),
        file_(file), location_(location), message_(message) {}

  const std::string& file() const { return file_; }
  const std::string& location() const { return location_; }
  const std::string& message() const { return message_; }

 private:
  // Parts quote the input (a JSON key, a glTF name) and may hold control
  // characters: they are escaped (\n, \xNN), so what() stays one line.
  static std::string compose(const std::string& f, const std::string& l, const std::string& m) {
    std::string s;
    if (!f.empty()) s += f + ": ";
    if (!l.empty()) s += l + ": ";
    s += m;
    std::string out;
    for (const unsigned char c : s) {
      if (c == '\n') {
        out += "\\n";
      } else if (c < 0x20 || c == 0x7f) {
        const char* digits = "0123456789abcdef";
        out += "\\x";
        out += digits[c >> 4];
        out += digits[c & 15];
      } else {
        out += static_cast<char>(c);
      }
    }
    return out;
  }
  std::string file_, location_, message_;
};

// Thrown when an output cannot be written (disk full, permissions, refusal to
// overwrite). Same one-line format as InputError.
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace sonar
