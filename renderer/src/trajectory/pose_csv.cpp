#include "trajectory/pose_csv.h"

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string_view>
#include <vector>

#include "common/error.h"
#include "common/input_file.h"
#include "trajectory/csv_records.h"

namespace sonar {
namespace {

enum Column { kFrame, kTime, kX, kY, kZ, kQw, kQx, kQy, kQz, kColumnCount };
constexpr std::array<const char*, kColumnCount> kColumnNames{"frame", "time_s", "x", "y", "z", "qw", "qx", "qy", "qz"};

// Quaternions shorter than this carry no orientation to normalise.
constexpr double kMinQuaternionNorm = 1e-12;
// Normalising in double leaves the norm within a few ulp of 1.
constexpr double kUnitNormTolerance = 4.0 * std::numeric_limits<double>::epsilon();

std::string_view trim(std::string_view s) {
  const auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\r'; };
  while (!s.empty() && blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && blank(s.back())) s.remove_suffix(1);
  return s;
}

// One data row's fields, with errors located at "line N, column <name>".
class RowReader {
 public:
  RowReader(const std::string& path, const CsvRecord& record, const std::array<std::size_t, kColumnCount>& index)
      : path_(path), line_(record.line), fields_(record.fields), index_(index) {}

  double real(Column c) const {
    const double v = number<double>(c, "a number");
    if (!std::isfinite(v)) fail(c, quoted(text(c)) + " is not a finite number");
    return v;
  }

  std::int64_t integer(Column c) const { return number<std::int64_t>(c, "an integer"); }
  std::size_t line() const { return line_; }

  [[noreturn]] void fail(Column c, const std::string& message) const {
    throw InputError(path_, location() + ", column " + kColumnNames[c], message);
  }
  [[noreturn]] void fail(const std::string& message) const { throw InputError(path_, location(), message); }

 private:
  // The whole field must be the number: "0.5x" or "1 2" is not 0.5 or 1.
  template <class T>
  T number(Column c, const std::string& kind) const {
    const std::string_view s = text(c);
    if (s.empty()) fail(c, "empty field, expected " + kind);
    std::string_view digits = s;
    // from_chars refuses the leading '+' that some writers put before a number.
    if (digits.size() > 1 && digits[0] == '+' && digits[1] != '-' && digits[1] != '+') digits.remove_prefix(1);
    T v{};
    const auto r = std::from_chars(digits.data(), digits.data() + digits.size(), v);
    if (r.ec == std::errc::result_out_of_range) fail(c, quoted(s) + " is out of range for " + kind);
    if (r.ec != std::errc() || r.ptr != digits.data() + digits.size()) fail(c, quoted(s) + " is not " + kind);
    return v;
  }

  // A field quoted in a message, cut short so that the message stays
  // readable, and on one line (a quoted field may hold line breaks).
  static std::string quoted(std::string_view s) {
    std::string out = "'";
    for (const char c : s.substr(0, 40)) {
      if (c == '\n') out += "\\n";
      else if (c == '\r') out += "\\r";
      else if (static_cast<unsigned char>(c) < 0x20) out += '?';
      else out += c;
    }
    return out + (s.size() > 40 ? "...'" : "'");
  }

  std::string location() const { return "line " + std::to_string(line_); }
  std::string_view text(Column c) const { return trim(fields_[index_[c]]); }

  const std::string& path_;
  std::size_t line_;
  const std::vector<std::string>& fields_;
  const std::array<std::size_t, kColumnCount>& index_;
};

// Where each required column sits in the header; extra columns are ignored.
std::array<std::size_t, kColumnCount> find_columns(const std::string& path, const CsvRecord& header) {
  constexpr std::size_t kAbsent = std::size_t(-1);
  std::array<std::size_t, kColumnCount> index;
  index.fill(kAbsent);
  const std::string where = "line " + std::to_string(header.line);
  for (std::size_t i = 0; i < header.fields.size(); ++i) {
    for (std::size_t c = 0; c < kColumnCount; ++c) {
      if (trim(header.fields[i]) != kColumnNames[c]) continue;
      if (index[c] != kAbsent)
        throw InputError(path, where, std::string("column ") + kColumnNames[c] + " appears twice");
      index[c] = i;
    }
  }
  std::string missing;
  std::size_t count = 0;
  for (std::size_t c = 0; c < kColumnCount; ++c) {
    if (index[c] != kAbsent) continue;
    missing += (missing.empty() ? "" : ", ") + std::string(kColumnNames[c]);
    ++count;
  }
  if (count > 0)
    throw InputError(path, where, (count == 1 ? "missing column " : "missing columns ") + missing);
  return index;
}

Pose read_pose(const RowReader& row) {
  Pose p;
  p.line = row.line();
  p.frame = row.integer(kFrame);
  p.time_s = row.real(kTime);
  p.position = Imath::V3d(row.real(kX), row.real(kY), row.real(kZ));
  const Imath::Quatd q(row.real(kQw), row.real(kQx), row.real(kQy), row.real(kQz));
  // The norm is taken of the quaternion scaled by its largest component, so
  // that components like 1e200 do not overflow on the way.
  const double largest = std::max({std::fabs(q.r), std::fabs(q.v.x), std::fabs(q.v.y), std::fabs(q.v.z)});
  const double norm = largest > 0.0 ? (q * (1.0 / largest)).length() * largest : 0.0;
  if (!(norm >= kMinQuaternionNorm)) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.3g", norm);
    row.fail(std::string("the quaternion (qw, qx, qy, qz) has norm ") + buf +
             ", too close to zero to give an orientation");
  }
  // A quaternion that is unit up to rounding is kept bit for bit, so that the
  // ground-truth CSV of a run reads back as exactly the poses it used.
  p.orientation = std::fabs(norm - 1.0) <= kUnitNormTolerance
                      ? q
                      : Imath::Quatd(q.r / norm, q.v.x / norm, q.v.y / norm, q.v.z / norm);
  return p;
}

}  // namespace

Trajectory load_pose_csv(const std::string& path) {
  std::string text = read_input_file(path, "pose CSV file");
  if (text.compare(0, 3, "\xEF\xBB\xBF") == 0) text.erase(0, 3);  // spreadsheets write a UTF-8 byte order mark
  // Rows are read as libcsv delivers them: the header first, then each pose.
  bool have_header = false;
  std::size_t header_line = 0, columns = 0;
  std::array<std::size_t, kColumnCount> index{};
  Trajectory t;
  read_csv_records(path, text, [&](const CsvRecord& record) {
    if (!have_header) {
      if (record.line != 1)
        throw InputError(path, "line 1",
                         "expected a header row (frame,time_s,x,y,z,qw,qx,qy,qz), found an empty line");
      index = find_columns(path, record);
      header_line = record.line;
      columns = record.fields.size();
      have_header = true;
      return;
    }
    // Blank lines are tolerated at the end of the file only.
    if (record.blank_line_before != 0)
      throw InputError(path, "line " + std::to_string(record.blank_line_before),
                       "blank line between pose rows (blank lines may only end the file)");
    const RowReader row(path, record, index);
    if (record.fields.size() != columns)
      row.fail("has " + std::to_string(record.fields.size()) + " fields, the header has " + std::to_string(columns));
    Pose p = read_pose(row);
    if (!t.poses.empty() && p.frame <= t.poses.back().frame)
      row.fail(kFrame, "frame " + std::to_string(p.frame) + " does not follow frame " +
                           std::to_string(t.poses.back().frame) + " (frames must increase strictly)");
    t.poses.push_back(p);
  });
  if (!have_header)
    throw InputError(path, "line 1", "expected a header row (frame,time_s,x,y,z,qw,qx,qy,qz), found an empty line");
  if (t.poses.empty())
    throw InputError(path, "line " + std::to_string(header_line + 1), "no pose rows after the header");
  return t;
}

std::string format_pose_csv(const Trajectory& trajectory) {
  std::string out;
  for (std::size_t c = 0; c < kColumnCount; ++c) out += (c ? "," : "") + std::string(kColumnNames[c]);
  out += '\n';
  out.reserve(out.size() + trajectory.poses.size() * 120);
  // Each number as the shortest text that reads back as exactly its value
  // (std::to_chars): 0.04 rather than 0.040000000000000001.
  char buf[512];
  for (const Pose& p : trajectory.poses) {
    const Imath::Quatd& q = p.orientation;
    char* at = std::to_chars(buf, buf + sizeof buf, static_cast<long long>(p.frame)).ptr;
    for (const double v : {p.time_s, p.position.x, p.position.y, p.position.z, q.r, q.v.x, q.v.y, q.v.z}) {
      *at++ = ',';
      at = std::to_chars(at, buf + sizeof buf, v).ptr;
    }
    *at++ = '\n';
    out.append(buf, at);
  }
  return out;
}

}  // namespace sonar
