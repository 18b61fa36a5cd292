// A file that cannot be put in place is an error giving the system's reason.
#include "common/atomic_file.h"

#include <fstream>

#include "writer_test_support.h"

namespace sonar {
namespace {

using AtomicFile = testing::ScratchDir;

// The rename's error was overwritten by the cleanup's: "Success".
TEST_F(AtomicFile, FailedRenameGivesItsReason) {
  const std::filesystem::path target = dir_ / "frame.png";
  std::filesystem::create_directories(target / "inside");  // a non-empty folder cannot be replaced by a file
  try {
    write_file_atomically(target, "bytes");
    ADD_FAILURE() << "no error";
  } catch (const OutputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("cannot rename temporary file into place: Is a directory"), std::string::npos) << what;
    EXPECT_EQ(what.find("Success"), std::string::npos) << what;
  }
  for (const auto& entry : std::filesystem::directory_iterator(dir_))  // no temporary file left behind
    EXPECT_EQ(entry.path().filename(), "frame.png");
}

}  // namespace
}  // namespace sonar
