#pragma once
// Pose CSV: header row, columns found by name, extra columns ignored.
//   frame,time_s,x,y,z,qw,qx,qy,qz
#include <string>

#include "trajectory/pose.h"

namespace sonar {

// Read as RFC 4180 CSV (csv_records.h): quoted fields, surrounding
// whitespace, CRLF line ends, a UTF-8 byte order mark and blank lines at the
// end are tolerated; malformed quoting is an error naming line and character. Quaternions are normalised; one that is
// already unit to rounding is kept bit for bit, so a written trajectory reads
// back exactly. Throws InputError(path, "line N" [+ ", column qx"], message)
// for a missing or empty file, a header without data rows, a missing or
// repeated column, a word in a number field ("'abc' is not a number"), NaN/Inf,
// a frame that is not an integer, a zero (norm < 1e-12) quaternion, a row whose
// field count differs from the header's, or frame numbers that do not increase.
Trajectory load_pose_csv(const std::string& path);

// Writes the same columns, each number as the shortest text that reads back
// exactly (std::to_chars): a written trajectory reads back bit for bit.
std::string format_pose_csv(const Trajectory& trajectory);

}  // namespace sonar
