#include "fuzzy_slam/io/beam_geometry.h"

#include <cmath>
#include <cstdio>
#include <optional>

namespace fuzzy_slam {
namespace io {

namespace {

constexpr double kDeg = M_PI / 180.0;

AngleUnit otherUnit(AngleUnit u) {
  return u == AngleUnit::Degrees ? AngleUnit::Radians : AngleUnit::Degrees;
}

double inDegrees(double v, AngleUnit u) {
  return u == AngleUnit::Degrees ? v : v / kDeg;
}

// Radians only for a value of at most 2 pi: larger ones cannot be an angle of one turn.
bool mayBe(const HeaderAngle& a, AngleUnit u) {
  return u == AngleUnit::Degrees || std::abs(a.value) <= 2.0 * M_PI + 1e-6;
}

// A laser's field of view lies in (0, 360] deg and its step is at least
// 0.01 deg (and below a quarter turn: a few beams only in the tests' logs).
bool plausible(double fov_deg, double res_deg) {
  return fov_deg > 0.0 && fov_deg <= 360.5 && res_deg >= 0.01 && res_deg <= 90.0;
}

// The span of n beams res apart that fits fov: (n - 1) res when n = fov /
// res + 1 (both ends included), n res when n = fov / res, to half a beam
// (plus 0.2 % of n for values written with few digits); 0 when neither fits.
double fittingSpan(size_t n, double fov_deg, double res_deg) {
  if (!(fov_deg > 0.0 && res_deg > 0.0)) return 0.0;
  const double m = fov_deg / res_deg, nd = static_cast<double>(n);
  const double tol = 0.5 + 0.002 * nd;
  if (std::abs(nd - (m + 1.0)) <= tol) return (nd - 1.0) * res_deg;
  if (std::abs(nd - m) <= tol) return nd * res_deg;
  return 0.0;
}

std::string read(const HeaderAngle& a, AngleUnit u) {
  return a.where + " in " + (u == AngleUnit::Degrees ? "degrees" : "radians");
}

// fov / n for an even n, fov / (n - 1) for an odd one (see the header).
double stepOf(size_t n, double fov) {
  return n % 2 == 0 ? fov / static_cast<double>(n) : fov / static_cast<double>(n > 1 ? n - 1 : 1);
}
// The span of n beams `step` apart, by the same rule.
double spanOf(size_t n, double step) {
  return step * static_cast<double>(n % 2 == 0 ? n : (n > 1 ? n - 1 : 1));
}

BeamGeometry make(size_t n, double fov, double step, const HeaderAngle& start,
                  std::optional<AngleUnit> start_unit, std::string how) {
  BeamGeometry g;
  g.fov = fov;
  g.angle_increment = step;
  g.angle_min = start.given ? inDegrees(start.value, start_unit.value_or(start.documented)) * kDeg
                            : -0.5 * fov;
  char head[160];
  std::snprintf(head, sizeof(head), "%zu beams %.4g deg apart from %.4g deg", n, step / kDeg,
                g.angle_min / kDeg);
  g.source = std::string(head) + ": " + how;
  return g;
}

}  // namespace

BeamGeometry resolveBeamGeometry(size_t n, const HeaderAngle& fov, const HeaderAngle& res,
                                 const HeaderAngle& start) {
  if (fov.given && res.given) {
    // The documented units first, then one value in the other unit, then both.
    const AngleUnit fd = fov.documented, rd = res.documented;
    const std::pair<AngleUnit, AngleUnit> tries[] = {
        {fd, rd}, {otherUnit(fd), rd}, {fd, otherUnit(rd)}, {otherUnit(fd), otherUnit(rd)}};
    for (const auto& [fu, ru] : tries) {
      if (!mayBe(fov, fu) || !mayBe(res, ru)) continue;
      const double f = inDegrees(fov.value, fu), r = inDegrees(res.value, ru);
      const double span = fittingSpan(n, f, r);
      if (!plausible(f, r) || span == 0.0) continue;
      std::string how = read(fov, fu) + ", " + read(res, ru);
      if (fu != fd || ru != rd) how += " (the only reading that fits the beam count)";
      // The span from the resolution: a field of view is often rounded (3.14159).
      return make(n, span * kDeg, r * kDeg, start, fu, how);
    }
  }
  // The field of view alone: a value of at most 2 pi in radians (no scanning
  // laser sees less than 6.3 deg), a larger one in degrees.
  std::optional<AngleUnit> fov_unit;
  if (fov.given) {
    const AngleUnit u = mayBe(fov, AngleUnit::Radians) ? AngleUnit::Radians : AngleUnit::Degrees;
    if (plausible(inDegrees(fov.value, u), 1.0)) fov_unit = u;
  }
  std::string warning;
  if (fov.given && res.given) {
    char what[96];
    std::snprintf(what, sizeof(what), " do not fit %zu beams in degrees or radians", n);
    warning = fov.where + " and " + res.where + what + "; using " +
              (fov_unit ? "the field of view" : "the resolution") + " alone";
  }
  BeamGeometry g;
  if (fov_unit) {
    const double f = inDegrees(fov.value, *fov_unit) * kDeg;
    g = make(n, f, stepOf(n, f), start, fov_unit,
             read(fov, *fov_unit) + ", step from the beam count");
  } else if (res.given) {
    std::optional<AngleUnit> ru;
    for (AngleUnit u : {res.documented, otherUnit(res.documented)})
      if (!ru && mayBe(res, u) && plausible(1.0, inDegrees(res.value, u))) ru = u;
    if (ru) {
      const double r = inDegrees(res.value, *ru) * kDeg;
      g = make(n, spanOf(n, r), r, start, std::nullopt,
               read(res, *ru) + ", field of view from the beam count");
    }
  }
  if (g.angle_increment == 0.0) {
    const double f = kDefaultFovDeg * kDeg;
    if ((fov.given || res.given) && warning.empty())
      warning = (fov.given ? fov.where : res.where) + " is not a laser's angle; using the default";
    g = make(n, f, stepOf(n, f), start, std::nullopt,
             "the default 180 deg field of view (no header value), step from the beam count");
  }
  g.warning = warning;
  return g;
}

}  // namespace io
}  // namespace fuzzy_slam
