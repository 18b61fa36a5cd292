#include "trajectory/pose_csv.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "common/error.h"
#include "support/process_temp_dir.h"

namespace sonar {
namespace {

const char* const kHeader = "frame,time_s,x,y,z,qw,qx,qy,qz\n";

std::string write_csv(const std::string& name, const std::string& text) {
  const auto path = test::process_temp_dir() / name;
  std::ofstream(path, std::ios::binary) << text;
  return path.string();
}

// Loads `text` as a pose CSV and returns the InputError, failing the test if none is thrown.
InputError load_error(const std::string& name, const std::string& text) {
  const std::string path = write_csv(name, text);
  try {
    load_pose_csv(path);
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
    return e;
  }
  ADD_FAILURE() << "no InputError for " << name;
  return InputError("", "", "");
}

TEST(PoseCsv, ReadsRowsInFileOrder) {
  const Trajectory t = load_pose_csv(write_csv("ok.csv", std::string(kHeader) +
                                                              "0,0,1,2,3,1,0,0,0\n"
                                                              "1,0.04,1.5,-2,0.25,0,0,0,1\n"));
  ASSERT_EQ(t.poses.size(), 2u);
  EXPECT_EQ(t.poses[0].frame, 0);
  EXPECT_EQ(t.poses[0].position, Imath::V3d(1, 2, 3));
  EXPECT_EQ(t.poses[0].orientation, Imath::Quatd(1, 0, 0, 0));
  EXPECT_EQ(t.poses[1].frame, 1);
  EXPECT_EQ(t.poses[1].time_s, 0.04);
  EXPECT_EQ(t.poses[1].position, Imath::V3d(1.5, -2, 0.25));
  EXPECT_EQ(t.poses[1].orientation, Imath::Quatd(0, 0, 0, 1));
}

TEST(PoseCsv, ColumnsInAnyOrderAndExtraColumnsIgnored) {
  const Trajectory t = load_pose_csv(write_csv("order.csv",
                                               "qz,note,y,frame,qx,x,z,qw,qy,time_s,speed\n"
                                               "0.5,hello,2,10,0.5,1,3,0.5,0.5,0.4,7\n"));
  ASSERT_EQ(t.poses.size(), 1u);
  const Pose& p = t.poses[0];
  EXPECT_EQ(p.frame, 10);
  EXPECT_EQ(p.time_s, 0.4);
  EXPECT_EQ(p.position, Imath::V3d(1, 2, 3));
  EXPECT_EQ(p.orientation, Imath::Quatd(0.5, 0.5, 0.5, 0.5));
}

TEST(PoseCsv, WhitespaceCrlfBomAndTrailingBlankLinesTolerated) {
  const Trajectory t = load_pose_csv(write_csv("crlf.csv",
                                               "\xEF\xBB\xBF frame , time_s,x,y,z,qw,qx,qy,qz \r\n"
                                               " 3 ,\t0.5 , 1 ,2,3, 1,0,0,0\r\n"
                                               "4,1,+1,2,3,1,0,0,0\r\n"
                                               "\r\n  \n\n"));
  ASSERT_EQ(t.poses.size(), 2u);
  EXPECT_EQ(t.poses[0].frame, 3);
  EXPECT_EQ(t.poses[0].time_s, 0.5);
  EXPECT_EQ(t.poses[1].frame, 4);
  EXPECT_EQ(t.poses[1].position.x, 1.0);
}

TEST(PoseCsv, LastLineWithoutNewline) {
  EXPECT_EQ(load_pose_csv(write_csv("nonl.csv", std::string(kHeader) + "0,0,0,0,0,1,0,0,0")).poses.size(), 1u);
}

TEST(PoseCsv, QuaternionIsNormalised) {
  const Trajectory t = load_pose_csv(write_csv("norm.csv", std::string(kHeader) +
                                                                "0,0,0,0,0,2,0,0,0\n"
                                                                "1,0,0,0,0,0,3,0,4\n"
                                                                "2,0,0,0,0,-1e200,1e200,1e200,1e200\n"
                                                                "3,0,0,0,0,0.5,-0.5,0.5,0.5\n"));
  ASSERT_EQ(t.poses.size(), 4u);
  EXPECT_EQ(t.poses[0].orientation, Imath::Quatd(1, 0, 0, 0));  // (2,0,0,0) is the identity
  EXPECT_NEAR(t.poses[1].orientation.v.x, 0.6, 1e-15);
  EXPECT_NEAR(t.poses[1].orientation.v.z, 0.8, 1e-15);
  EXPECT_NEAR(t.poses[2].orientation.r, -0.5, 1e-15);  // huge components neither overflow nor lose the sign
  EXPECT_NEAR(t.poses[2].orientation.v.y, 0.5, 1e-15);
  EXPECT_EQ(t.poses[3].orientation, Imath::Quatd(0.5, -0.5, 0.5, 0.5));  // a unit quaternion is kept bit for bit
  for (const Pose& p : t.poses) EXPECT_NEAR(p.orientation.length(), 1.0, 1e-15);
}

TEST(PoseCsv, FormatRoundTripIsExact) {
  Trajectory t;
  Pose a;
  a.frame = -5;
  a.time_s = 1.0 / 3.0;
  a.position = Imath::V3d(0.1, -1e-300, 12345.678901234567);
  a.orientation = Imath::Quatd(std::sqrt(0.5), 0, 0, std::sqrt(0.5));
  Pose b;
  b.frame = 9000000000000;
  b.time_s = 5e-324;
  b.position = Imath::V3d(-0.0, 2.0 / 3.0, 1e300);
  b.orientation = Imath::Quatd(1, 0, 0, 0);
  t.poses = {a, b};
  const std::string text = format_pose_csv(t);
  EXPECT_EQ(text.substr(0, text.find('\n') + 1), kHeader);
  const Trajectory back = load_pose_csv(write_csv("roundtrip.csv", text));
  ASSERT_EQ(back.poses.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(back.poses[i].frame, t.poses[i].frame);
    EXPECT_EQ(back.poses[i].time_s, t.poses[i].time_s);
    EXPECT_EQ(back.poses[i].position, t.poses[i].position);
    EXPECT_EQ(back.poses[i].orientation.r, t.poses[i].orientation.r);
    EXPECT_EQ(back.poses[i].orientation.v, t.poses[i].orientation.v);
  }
  EXPECT_EQ(format_pose_csv(back), text);
}

TEST(PoseCsv, FormatWritesTheShortestExactNumbers) {
  Trajectory t;
  Pose p;
  p.frame = 12;
  p.time_s = 0.04;
  p.position = Imath::V3d(0.1, -2.5, 1e-7);
  p.orientation = Imath::Quatd(1, 0, -0.0, 0.5);
  t.poses = {p};
  EXPECT_EQ(format_pose_csv(t), std::string(kHeader) + "12,0.04,0.1,-2.5,1e-07,1,0,-0,0.5\n");
}

// The ground-truth CSV of a run holds normalised quaternions; read back, they must not move.
TEST(PoseCsv, NormalisedPosesReadBackUnchanged) {
  std::string text = kHeader;
  for (int i = 0; i < 200; ++i) {
    const double a = 0.37 * i, b = 1.3 * i + 0.1;
    char row[256];
    std::snprintf(row, sizeof row, "%d,0,0,0,0,%.17g,%.17g,%.17g,%.17g\n", i, 3 * std::cos(a), std::sin(a) * std::cos(b),
                  -7 * std::sin(a) * std::sin(b), 0.01 * i);
    text += row;
  }
  const Trajectory once = load_pose_csv(write_csv("n1.csv", text));
  const std::string written = format_pose_csv(once);
  EXPECT_EQ(format_pose_csv(load_pose_csv(write_csv("n2.csv", written))), written);
}

TEST(PoseCsv, FormatOfNoPosesIsTheHeader) { EXPECT_EQ(format_pose_csv(Trajectory{}), kHeader); }

TEST(PoseCsv, MissingFile) {
  try {
    load_pose_csv("/nonexistent/poses.csv");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "/nonexistent/poses.csv");
    EXPECT_NE(e.message().find("cannot open"), std::string::npos) << e.what();
  }
}

TEST(PoseCsv, EmptyFile) { EXPECT_EQ(load_error("empty.csv", "").location(), "line 1"); }

TEST(PoseCsv, HeaderOnly) {
  const InputError e = load_error("header.csv", std::string(kHeader) + "\n\n");
  EXPECT_EQ(e.location(), "line 2");
  EXPECT_NE(e.message().find("no pose rows"), std::string::npos);
}

TEST(PoseCsv, MissingColumn) {
  const InputError e = load_error("noqw.csv", "frame,time_s,x,y,z,qx,qy,qz\n0,0,0,0,0,0,0,0\n");
  EXPECT_EQ(e.location(), "line 1");
  EXPECT_EQ(e.message(), "missing column qw");
}

TEST(PoseCsv, MissingColumnsAreAllNamed) {
  EXPECT_EQ(load_error("nopos.csv", "frame,time_s,qw,qx,qy,qz\n").message(), "missing columns x, y, z");
}

TEST(PoseCsv, DuplicateColumn) {
  EXPECT_NE(load_error("dup.csv", "frame,time_s,x,y,z,qw,qx,qy,qz,x\n").message().find("column x appears twice"),
            std::string::npos);
}

struct BadCell {
  const char* row;       // the third data row (line 4 of the file)
  const char* location;  // expected location
  const char* message;   // a part of the message expected
};

void PrintTo(const BadCell& c, std::ostream* os) { *os << c.row; }

class BadCellTest : public ::testing::TestWithParam<BadCell> {};

TEST_P(BadCellTest, NamesLineAndColumn) {
  const BadCell& c = GetParam();
  const std::string text = std::string(kHeader) + "0,0,0,0,0,1,0,0,0\n1,0,0,0,0,1,0,0,0\n" + c.row + "\n";
  const InputError e = load_error("bad.csv", text);
  EXPECT_EQ(e.location(), c.location) << e.what();
  EXPECT_NE(e.message().find(c.message), std::string::npos) << e.what();
}

INSTANTIATE_TEST_SUITE_P(
    EveryCheck, BadCellTest,
    ::testing::Values(BadCell{"2,0,0,0,0,1,abc,0,0", "line 4, column qx", "'abc' is not a number"},
                      BadCell{"2,0,0,0,0,1,0.5x,0,0", "line 4, column qx", "'0.5x' is not a number"},
                      BadCell{"2,0,0,0,0,1,0,0 0,0", "line 4, column qy", "'0 0' is not a number"},
                      BadCell{"2,0,0,0,0,1,0,0,aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa",
                              "line 4, column qz", "'aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa...' is not a number"},
                      BadCell{"2,0,+-1,0,0,1,0,0,0", "line 4, column x", "'+-1' is not a number"},
                      BadCell{"2,0,0,0,0,1,0,0,0x1p3", "line 4, column qz", "is not a number"},
                      BadCell{"2,0,nan,0,0,1,0,0,0", "line 4, column x", "'nan' is not a finite number"},
                      BadCell{"2,0,0,-inf,0,1,0,0,0", "line 4, column y", "not a finite number"},
                      BadCell{"2,0,0,0,1e999,1,0,0,0", "line 4, column z", "out of range"},
                      BadCell{"2,,0,0,0,1,0,0,0", "line 4, column time_s", "empty field"},
                      BadCell{"2.5,0,0,0,0,1,0,0,0", "line 4, column frame", "'2.5' is not an integer"},
                      BadCell{"two,0,0,0,0,1,0,0,0", "line 4, column frame", "not an integer"},
                      BadCell{"+-2,0,0,0,0,1,0,0,0", "line 4, column frame", "not an integer"},
                      BadCell{"99999999999999999999,0,0,0,0,1,0,0,0", "line 4, column frame", "out of range"},
                      BadCell{"1,0,0,0,0,1,0,0,0", "line 4, column frame", "frame 1 does not follow frame 1"},
                      BadCell{"0,0,0,0,0,1,0,0,0", "line 4, column frame", "frame 0 does not follow frame 1"},
                      BadCell{"2,0,0,0,0,0,0,0,0", "line 4", "quaternion"},
                      BadCell{"2,0,0,0,0,1e-13,0,0,0", "line 4", "too close to zero"},
                      BadCell{"2,0,0,0,0,1,0,0", "line 4", "has 8 fields, the header has 9"},
                      BadCell{"2,0,0,0,0,1,0,0,0,0", "line 4", "has 10 fields"},
                      BadCell{"2", "line 4", "has 1 fields"}));

TEST(PoseCsv, BlankLineInsideTheDataIsAnError) {
  const InputError e = load_error("gap.csv", std::string(kHeader) + "0,0,0,0,0,1,0,0,0\n\n1,0,0,0,0,1,0,0,0\n");
  EXPECT_EQ(e.location(), "line 3");
}

TEST(PoseCsv, QuotedHeaderAndFieldsAsSpreadsheetsWriteThem) {
  // Every field quoted (as by Python's csv.QUOTE_ALL), blanks inside the
  // quotes, and an extra column whose text holds a comma, quotes and a line
  // break: the row after it is still located on its own line.
  const std::string text =
      "\"frame\",\"time_s\",\"x\",\"y\",\"z\",\"qw\",\"qx\",\"qy\",\"qz\",\"note\"\n"
      "\"7\",\" 0.5 \",\"1\",\"2\",\"3\",\"1\",\"0\",\"0\",\"0\",\"dive 1, \"\"start\"\"\nsecond line\"\n"
      "8,1,1,2,3,1,0,0,0,plain\n";
  const Trajectory t = load_pose_csv(write_csv("quoted.csv", text));
  ASSERT_EQ(t.poses.size(), 2u);
  EXPECT_EQ(t.poses[0].frame, 7);
  EXPECT_EQ(t.poses[0].time_s, 0.5);
  EXPECT_EQ(t.poses[0].position, Imath::V3d(1, 2, 3));
  EXPECT_EQ(t.poses[1].frame, 8);

  const InputError e = load_error("quoted_bad.csv", text + "9,1,1,2,3,1,0,0,x,\"\"\n");
  EXPECT_EQ(e.location(), "line 5, column qz") << e.what();
}

TEST(PoseCsv, MalformedQuotingNamesLineAndCharacter) {
  const InputError e = load_error("quote.csv", std::string(kHeader) + "0,0,0,0,0,1,0,0,0\n2,0,0,0,0,1,0,q\"x,0\n");
  EXPECT_EQ(e.location(), "line 3");
  EXPECT_NE(e.message().find("malformed quoting at character 16"), std::string::npos) << e.what();
}

TEST(PoseCsv, UnclosedQuoteNamesTheLineItOpensOn) {
  const InputError e =
      load_error("open.csv", std::string(kHeader) + "0,\"0,0,0,0,1,0,0,0\n1,0,0,0,0,1,0,0,0\n");
  EXPECT_EQ(e.location(), "line 2");
  EXPECT_NE(e.message().find("never closed"), std::string::npos) << e.what();
}

TEST(PoseCsv, LineBreakInANumberFieldIsShownEscaped) {
  const InputError e = load_error("break.csv", std::string(kHeader) + "0,\"1\n2\",0,0,0,1,0,0,0\n");
  EXPECT_EQ(e.location(), "line 2, column time_s");
  EXPECT_EQ(e.message(), "'1\\n2' is not a number");
}

TEST(PoseCsv, ErrorReadsAsOneLine) {
  const std::string path = write_csv("one.csv", std::string(kHeader) + "0,0,0,0,0,1,0,0,0\n1,0,0,0,0,1,0,0,0\n"
                                                                          "2,0,0,0,0,1,0,0,0\n3,0,0,0,0,1,0,0,0\n"
                                                                          "4,0,0,0,0,1,0,0,0\n5,0,0,0,0,1,abc,0,0\n");
  try {
    load_pose_csv(path);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": line 7, column qx: 'abc' is not a number");
  }
}

}  // namespace
}  // namespace sonar
