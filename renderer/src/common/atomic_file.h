#pragma once
// Atomic output: write to ".<stem>.tmp-<host>-<pid>-<n><ext>" in the same
// folder, then rename over <path>. An interrupted run leaves at most a
// temporary file, never a half-written output under its final name; the
// temporary's name says which process wrote it, so that the next run in the
// folder can tell its own project's leftovers from a live writer's.
#include <filesystem>
#include <functional>
#include <string>

namespace sonar {

// A fresh temporary name for `path` (the next one write_atomically would use),
// which parse_temp_name and remove_stale_temp_files recognise.
std::filesystem::path temporary_path(const std::filesystem::path& path);

// Calls write(tmp_path) and renames tmp_path to path when it returns. If write
// throws, the temporary is removed and the exception propagates. Throws
// OutputError if the rename fails.
void write_atomically(const std::filesystem::path& path,
                      const std::function<void(const std::filesystem::path& tmp_path)>& write);

// Same, for a whole text/binary buffer.
void write_file_atomically(const std::filesystem::path& path, const std::string& bytes);

// Who wrote a temporary file, read from its name.
struct TempFileOwner {
  std::string host;  // empty for the names of earlier versions (".<stem>.tmp-<pid>-<n><ext>")
  long pid = 0;
};
// Whether `filename` (no folder) is a temporary name write_atomically gives.
bool parse_temp_name(const std::string& filename, TempFileOwner& owner);

// Removes the temporary files in `dir` that this process wrote. Returns how many.
std::size_t remove_own_temp_files(const std::filesystem::path& dir);
// Removes the temporary files in `dir` that no live writer owns: this host's
// whose process is gone, and other hosts' (a folder shared by a cluster) not
// modified for `foreign_age` seconds. Returns how many.
std::size_t remove_stale_temp_files(const std::filesystem::path& dir, double foreign_age = 3600.0);

}  // namespace sonar
