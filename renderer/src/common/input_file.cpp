#include "common/input_file.h"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/error.h"

namespace sonar {

std::string irregular_file_reason(const std::string& path) {
  std::error_code ec;
  const std::filesystem::file_status st = std::filesystem::status(path, ec);
  if (ec || st.type() == std::filesystem::file_type::not_found || st.type() == std::filesystem::file_type::regular)
    return "";
  if (st.type() == std::filesystem::file_type::directory) return "is a directory";
  return "is not a regular file (a FIFO, socket or device)";
}

std::string read_input_file(const std::string& path, const std::string& what) {
  const std::string irregular = irregular_file_reason(path);
  if (!irregular.empty()) throw InputError(path, "", irregular + ", not a " + what);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "", std::string("cannot open: ") + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw InputError(path, "", "read error");
  return ss.str();
}

}  // namespace sonar
