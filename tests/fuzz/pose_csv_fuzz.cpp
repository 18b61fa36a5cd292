// Fuzz target: a pose CSV, read as sonar-render reads it
// (trajectory/pose_csv.h), then the checks a run makes of its poses. The
// reader's promises are checked too: frames strictly increasing, unit
// quaternions, and a trajectory written back (format_pose_csv) reading back
// bit for bit.
#include <cmath>
#include <cstring>

#include "fuzz_target.h"
#include "render/run_checks.h"
#include "trajectory/pose_csv.h"

namespace sonar::fuzz {

namespace {

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

bool same_pose(const Pose& a, const Pose& b) {
  return a.frame == b.frame && same_bits(a.time_s, b.time_s) && same_bits(a.position.x, b.position.x) &&
         same_bits(a.position.y, b.position.y) && same_bits(a.position.z, b.position.z) &&
         same_bits(a.orientation.r, b.orientation.r) && same_bits(a.orientation.v.x, b.orientation.v.x) &&
         same_bits(a.orientation.v.y, b.orientation.v.y) && same_bits(a.orientation.v.z, b.orientation.v.z);
}

}  // namespace

std::string fuzz_input(std::string_view data) {
  clear_work_dir();
  const std::string path = write_work_file("poses.csv", data);
  return outcome_of([&] {
    const Trajectory t = load_pose_csv(path);
    fuzz_check(!t.poses.empty(), "a trajectory without poses was accepted");
    std::vector<const Pose*> poses;
    for (std::size_t i = 0; i < t.poses.size(); ++i) {
      const Pose& p = t.poses[i];
      fuzz_check(i == 0 || p.frame > t.poses[i - 1].frame, "frames do not increase at line " + std::to_string(p.line));
      fuzz_check(std::abs(p.orientation.length() - 1.0) < 1e-12, "quaternion not unit at line " + std::to_string(p.line));
      fuzz_check(std::isfinite(p.time_s) && std::isfinite(p.position.x) && std::isfinite(p.position.y) &&
                     std::isfinite(p.position.z),
                 "non-finite value at line " + std::to_string(p.line));
      poses.push_back(&p);
    }
    const std::string written = format_pose_csv(t);
    const Trajectory again = load_pose_csv(write_work_file("again.csv", written));
    fuzz_check(again.poses.size() == t.poses.size(), "written trajectory reads back with another pose count");
    for (std::size_t i = 0; i < t.poses.size(); ++i)
      fuzz_check(same_pose(t.poses[i], again.poses[i]),
                 "pose of line " + std::to_string(t.poses[i].line) + " does not read back bit for bit");
    check_pose_precision(poses, Imath::V3d(0.0), SonarDescription{}, path);
  });
}

}  // namespace sonar::fuzz
