// Where a log's beams point, from what its header says (CARMEN PARAM lines,
// a ROBOTLASER1 line's own fields), cross-checked against the beam count: a
// field of view and a resolution fit n beams when n = fov / res + 1 (both
// ends included) or n = fov / res. Writers disagree on units (a CARMEN log
// with laser_front_laser_fov 3.14159 in radians next to a resolution of 0.5
// in degrees), so each value is read in its format's documented unit or, when
// only that fits and the value is at most 2 pi, in the other one.
#pragma once

#include <cstddef>
#include <string>

namespace fuzzy_slam {
namespace io {

enum class AngleUnit { Degrees, Radians };

// One angle of a header: its value, the unit its format documents, and
// where it was read ("PARAM laser_front_laser_fov 3.14159 (line 5)").
struct HeaderAngle {
  bool given = false;
  double value = 0.0;
  AngleUnit documented = AngleUnit::Degrees;
  std::string where;
};

struct BeamGeometry {
  double angle_min = 0.0;        // rad, the first beam
  double angle_increment = 0.0;  // rad
  double fov = 0.0;              // rad, first to last beam plus one step when n = fov / res
  std::string source;            // how it was read, for the log and summary.json
  std::string warning;           // non-empty: the header does not fit the beam count
};

// The default field of view of a log whose header says nothing (FLASER: 180
// deg in front of the robot).
constexpr double kDefaultFovDeg = 180.0;

// `start`: the first beam's angle when the header gives it (ROBOTLASER1), in
// the field of view's unit; otherwise the beams are centred on the front.
// Without a resolution the step comes from the field of view: fov / n for an
// even n (a 180-beam SICK log: 1 deg, -90..+89 deg) and fov / (n - 1) for an
// odd one (181 or 361 readings include both ends). Without a field of view
// the resolution spans (n - 1) or n steps the same way.
BeamGeometry resolveBeamGeometry(size_t beams, const HeaderAngle& fov,
                                 const HeaderAngle& resolution,
                                 const HeaderAngle& start = HeaderAngle());

}  // namespace io
}  // namespace fuzzy_slam
