#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include <Imath/ImathQuat.h>
#include <Imath/ImathVec.h>

namespace sonar {

// Pose of the sonar in the world. `orientation` rotates body -> world and is
// normalised on load. Body frame: x forward (boresight), y port, z up.
struct Pose {
  std::int64_t frame = 0;
  double time_s = 0.0;
  Imath::V3d position{0.0, 0.0, 0.0};  // Imath leaves a default vector uninitialised
  Imath::Quatd orientation;  // Imath::Quatd(r = w, v = (x, y, z))
  std::size_t line = 0;      // its row's line in the pose CSV, for messages (0: not read from a file)
};

struct Trajectory {
  std::vector<Pose> poses;   // in file order; frame numbers strictly increasing
};

}  // namespace sonar
