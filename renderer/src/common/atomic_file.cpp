#include "common/atomic_file.h"

#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstring>
#include <fstream>
#include <regex>
#include <system_error>
#include <unistd.h>

#include "common/error.h"

namespace sonar {

namespace fs = std::filesystem;

namespace {

// The host name, without the characters a file name or the parse cannot take.
const std::string& host_name() {
  static const std::string name = [] {
    char buf[256] = {};
    std::string h = ::gethostname(buf, sizeof buf - 1) == 0 ? buf : "";
    for (char& c : h)
      if (c == '/' || c == '-' || c == ' ') c = '_';
    return h.empty() ? std::string("host") : h;
  }();
  return name;
}

template <class F>
std::size_t remove_temps_if(const fs::path& dir, F&& remove_it) {
  std::size_t n = 0;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    TempFileOwner owner;
    if (!parse_temp_name(it->path().filename().string(), owner) || !remove_it(*it, owner)) continue;
    std::error_code rm;
    if (fs::remove(it->path(), rm)) ++n;
  }
  return n;
}

}  // namespace

fs::path temporary_path(const fs::path& path) {
  static std::atomic<unsigned long> counter{0};
  fs::path tmp = path;
  // Keep the extension last: image libraries choose the codec from it.
  tmp.replace_filename("." + path.stem().string() + ".tmp-" + host_name() + "-" + std::to_string(::getpid()) + "-" +
                       std::to_string(counter++) + path.extension().string());
  return tmp;
}

void write_atomically(const fs::path& path, const std::function<void(const fs::path&)>& write) {
  const fs::path tmp = temporary_path(path);
  try {
    write(tmp);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    const std::string reason = ec.message();  // before remove() reuses ec
    fs::remove(tmp, ec);
    throw OutputError(path.string() + ": cannot rename temporary file into place: " + reason);
  }
}

void write_file_atomically(const fs::path& path, const std::string& bytes) {
  write_atomically(path, [&](const fs::path& tmp) {
    errno = 0;
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw OutputError(path.string() + ": cannot open for writing: " + std::strerror(errno));
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) throw OutputError(path.string() + ": write failed: " + std::strerror(errno ? errno : EIO));
  });
}

bool parse_temp_name(const std::string& filename, TempFileOwner& owner) {
  static const std::regex current(R"(\..+\.tmp-([^-/]+)-([0-9]{1,9})-[0-9]+(\.[A-Za-z0-9]+)?)");
  static const std::regex earlier(R"(\..+\.tmp-([0-9]{1,9})-[0-9]+(\.[A-Za-z0-9]+)?)");
  std::smatch m;
  if (std::regex_match(filename, m, current)) {
    owner = {m[1].str(), std::stol(m[2].str())};
    return true;
  }
  if (std::regex_match(filename, m, earlier)) {
    owner = {"", std::stol(m[1].str())};
    return true;
  }
  return false;
}

std::size_t remove_own_temp_files(const fs::path& dir) {
  const long pid = ::getpid();
  return remove_temps_if(dir, [&](const fs::directory_entry&, const TempFileOwner& o) {
    return o.host == host_name() && o.pid == pid;
  });
}

std::size_t remove_stale_temp_files(const fs::path& dir, double foreign_age) {
  const auto now = fs::file_time_type::clock::now();
  return remove_temps_if(dir, [&](const fs::directory_entry& e, const TempFileOwner& o) {
    if (o.host.empty() || o.host == host_name())  // earlier versions' names were written on this host
      return o.pid != ::getpid() && ::kill(static_cast<pid_t>(o.pid), 0) != 0 && errno == ESRCH;
    std::error_code ec;
    const auto written = e.last_write_time(ec);
    return !ec && std::chrono::duration<double>(now - written).count() > foreign_age;
  });
}

}  // namespace sonar
