#include "fuzzy_slam/local_map_builder.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "fuzzy_slam/parameter_table.h"

namespace fuzzy_slam {

void validate(const LocalMapOptions& o) {
  checkRanges(localMapParameters(), o);
}

LocalMapBuilder::LocalMapBuilder(const ConfidenceModel& model, LocalMapOptions options)
    : model_(model), options_(options) {
  validate(options_);
}

namespace {
// Reading k of `scan` as (rho, phi) in the sensor frame and what it means.
enum class Reading { Hit, MaxRange, Invalid };
Reading classify(const Scan& scan, size_t k) {
  if (scan.isValid(k)) return Reading::Hit;
  if (scan.isMaxRange(k)) return Reading::MaxRange;
  return Reading::Invalid;
}
}  // namespace

std::vector<WeightedPoint> LocalMapBuilder::hitPoints(const Scan& scan) const {
  std::vector<WeightedPoint> pts;
  pts.reserve(scan.ranges.size());
  for (size_t k = 0; k < scan.ranges.size(); ++k) {
    if (classify(scan, k) != Reading::Hit) continue;
    const double rho = scan.ranges[k], phi = scan.angle(k);
    const float w = static_cast<float>(model_.kOfRange(rho));
    if (w <= model_.profile().k_floor || w <= 0.f) continue;
    pts.push_back({{rho * std::cos(phi), rho * std::sin(phi)}, w});
  }
  return pts;
}

void LocalMapBuilder::build(const Scan& scan, const Pose2D& pose, LocalFuzzyMap& out) const {
  const double clear = options_.max_range_clear_distance;
  const double res = options_.resolution;
  const double dt = model_.deltaTheta(scan.angle_increment);
  // How far a no-return clears free space (0: not at all).
  const double clear_len =
      clear > 0 ? std::min(clear, scan.range_max > 0 ? scan.range_max : clear) : 0.0;
  // The box the readings reach, so the map finds its tiles by a table.
  double x0 = pose.x, x1 = pose.x, y0 = pose.y, y1 = pose.y;
  for (size_t k = 0; k < scan.ranges.size(); ++k) {
    const Reading kind = classify(scan, k);
    double reach;
    if (kind == Reading::Hit)
      reach = scan.ranges[k] + model_.deltaR(scan.ranges[k]);
    else if (kind == Reading::MaxRange && clear_len > 0)
      reach = clear_len;
    else
      continue;
    const double a = pose.theta + scan.angle(k);
    const double x = pose.x + reach * std::cos(a), y = pose.y + reach * std::sin(a);
    x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
  }
  const double m = res + (x1 - x0 + y1 - y0) * dt;  // lateral spread of the supports
  out.reset(res, static_cast<int>(std::floor((x0 - m) / res)),
            static_cast<int>(std::floor((y0 - m) / res)),
            static_cast<int>(std::floor((x1 + m) / res)),
            static_cast<int>(std::floor((y1 + m) / res)));
  out.sensor_pose = pose;
  if (!(dt > 0)) return;  // no angular step and no delta_theta: nothing to draw

  // Eq. (3): the free cone of each beam from the sensor to rho - dr, value =
  // the angular factor. It is drawn as lines (grid traversals): one on the
  // beam's centre line (P = 1) and one every half beam step across the cone.
  // With the neighbouring beams' lines this keeps every cell of the union
  // (eq. 6) within 0.25 of its supremum whatever the cone's width. The lines
  // half a step off the centre are where two neighbouring beams' lattices
  // meet, with the same value: each is drawn once, to the longer of the two
  // beams' lengths (the same union, a third fewer traversals when delta_theta
  // is the beam step). The parabolic rise to 0 at rho is drawn by addObstacle.
  const size_t n = scan.ranges.size();
  std::vector<double> len(n, 0.0);
  for (size_t k = 0; k < n; ++k) {
    const Reading kind = classify(scan, k);
    double r_end = 0.0;
    if (kind == Reading::Hit)
      r_end = scan.ranges[k] - model_.deltaR(scan.ranges[k]);
    else if (kind == Reading::MaxRange)
      r_end = clear_len;
    if (options_.space_max_range > 0) r_end = std::min(r_end, options_.space_max_range);
    len[k] = std::max(r_end, 0.0);
  }
  const double half_step =
      std::abs(scan.angle_increment) > 0 ? 0.5 * std::abs(scan.angle_increment) : 0.5 * dt;
  const bool shared_lines = std::abs(scan.angle_increment) > 0 && half_step < dt;
  const float shared_value = static_cast<float>(ConfidenceModel::angularFactor(half_step, dt));
  // The ternary map's evidence (LocalCell::hits, passes) is counted along the
  // centre lines, free space no farther than the cones reach.
  const double pass_len =
      options_.space_max_range > 0 ? options_.space_max_range : std::numeric_limits<double>::max();
  for (size_t k = 0; k < n; ++k) {
    const double phi = scan.angle(k);
    const Reading kind = classify(scan, k);
    const bool hit = kind == Reading::Hit;
    if (hit || (kind == Reading::MaxRange && clear_len > 0)) {
      const BeamCount count{hit ? scan.ranges[k] : clear_len, pass_len, hit};
      traverseCounting(pose, pose.theta + phi, len[k] > 0 ? len[k] : -1.0, 1.f, count, out);
    }
    if (len[k] > 0) {
      for (int j = shared_lines ? 2 : 1; j * half_step < dt; ++j) {
        const float value = static_cast<float>(ConfidenceModel::angularFactor(j * half_step, dt));
        traverse(pose, pose.theta + phi + j * half_step, len[k], value, out);
        traverse(pose, pose.theta + phi - j * half_step, len[k], value, out);
      }
    }
    if (!shared_lines) continue;
    // The line between beams k - 1 and k (and after the last beam).
    const double before = k > 0 ? len[k - 1] : 0.0;
    const double mid = k > 0 ? 0.5 * (scan.angle(k - 1) + phi) : phi - 0.5 * scan.angle_increment;
    if (std::max(before, len[k]) > 0)
      traverse(pose, pose.theta + mid, std::max(before, len[k]), shared_value, out);
    if (k + 1 == n && len[k] > 0)
      traverse(pose, pose.theta + phi + 0.5 * scan.angle_increment, len[k], shared_value, out);
  }
  for (size_t k = 0; k < n; ++k)
    if (classify(scan, k) == Reading::Hit)
      addObstacle(scan.ranges[k], scan.angle(k), dt, pose, out);
}

// Eq. (2) over the reading's support (and eq. (3) where it overlaps it)
// |r - rho| <= dr, |theta - phi| <= dtheta, sampled on a polar lattice
// symmetric about the peak, so that the peak (rho, phi) itself is a sample:
// its cell receives exactly K(rho). Samples are at most a third of a cell
// apart: coarser under-samples the supremum, finer only costs time
// (Decisions: obstacle lattice spacing, in bench/RESULTS.md).
void LocalMapBuilder::addObstacle(double rho, double phi, double dt, const Pose2D& pose,
                                  LocalFuzzyMap& out) const {
  const double k_rho = model_.kOfRange(rho);
  if (k_rho <= model_.profile().k_floor || k_rho <= 0) return;
  out.hits.push_back(
      {{pose.x + rho * std::cos(pose.theta + phi), pose.y + rho * std::sin(pose.theta + phi)},
       static_cast<float>(k_rho)});
  const double res = options_.resolution;
  const double dr = model_.deltaR(rho);
  const int nr = static_cast<int>(std::ceil(dr / std::min(dr / 4.0, res / 3.0)));
  const int nt = static_cast<int>(std::ceil(dt / std::min(dt / 4.0, res / (3.0 * rho))));
  const double inv = 1.0 / res;
  for (int j = -nt + 1; j < nt; ++j) {
    const double v = static_cast<double>(j) / nt;  // (theta - phi) / dtheta
    const double ft = 1.0 - v * v;
    const double a = pose.theta + phi + v * dt;
    const double c = std::cos(a), s = std::sin(a);
    for (int i = -nr; i < nr; ++i) {
      const double u = static_cast<double>(i) / nr;  // (r - rho) / dr
      const double r = rho + u * dr;
      const double shape = (1.0 - u * u) * ft;
      const float b = static_cast<float>(k_rho * shape);
      const int ix = static_cast<int>(std::floor((pose.x + r * c) * inv));
      const int iy = static_cast<int>(std::floor((pose.y + r * s) * inv));
      LocalCell& cell = out.at(ix, iy);
      cell.occupied = std::max(cell.occupied, b);
      cell.occupied_shape = std::max(cell.occupied_shape, static_cast<float>(shape));
      // Eq. (3), first case, on the same lattice: P rises from 0 at rho to
      // the angular factor at rho - dr.
      if (u <= 0) cell.space = std::max(cell.space, static_cast<float>(u * u * ft));
    }
  }
}

namespace {
// A grid traversal (Amanatides & Woo) of the line from `pose` at angle a: the
// current cell and the distances along the line to its next x and y cell
// boundaries.
struct GridRay {
  int ix, iy, sx, sy;
  double tx, ty, tdx, tdy;
  GridRay(const Pose2D& pose, double a, double res) {
    const double inv = 1.0 / res;
    const double c = std::cos(a), s = std::sin(a);
    ix = static_cast<int>(std::floor(pose.x * inv)),
    iy = static_cast<int>(std::floor(pose.y * inv));
    sx = c > 0 ? 1 : -1, sy = s > 0 ? 1 : -1;
    const double big = std::numeric_limits<double>::infinity();
    tdx = c != 0 ? res / std::abs(c) : big, tdy = s != 0 ? res / std::abs(s) : big;
    tx = c != 0 ? ((sx > 0 ? (ix + 1) * res - pose.x : pose.x - ix * res) / std::abs(c)) : big;
    ty = s != 0 ? ((sy > 0 ? (iy + 1) * res - pose.y : pose.y - iy * res) / std::abs(s)) : big;
  }
  double next() const { return std::min(tx, ty); }  // where the line enters the next cell
  void step() {
    if (tx < ty)
      tx += tdx, ix += sx;
    else
      ty += tdy, iy += sy;
  }
};
}  // namespace

// Every cell crossed by the ray from the sensor at angle a up to len gets
// at least `value`: no cell the line clips is missed.
void LocalMapBuilder::traverse(const Pose2D& pose, double a, double len, float value,
                               LocalFuzzyMap& out) const {
  GridRay ray(pose, a, options_.resolution);
  while (true) {
    float& cell = out.at(ray.ix, ray.iy).space;
    cell = std::max(cell, value);
    if (ray.next() > len) break;
    ray.step();
  }
}

// traverse() of a beam's centre line, which also counts the reading: the
// same traversal goes on to the reading's end cell, with a pass in each cell
// before it entered within count.pass_len and a hit (a no-return: a pass) in
// it. The cells drawn are traverse()'s.
void LocalMapBuilder::traverseCounting(const Pose2D& pose, double a, double len, float value,
                                       const BeamCount& count, LocalFuzzyMap& out) const {
  const double inv = 1.0 / options_.resolution;
  GridRay ray(pose, a, options_.resolution);
  const int ex = static_cast<int>(std::floor((pose.x + count.end * std::cos(a)) * inv)),
            ey = static_cast<int>(std::floor((pose.y + count.end * std::sin(a)) * inv));
  double entered = 0.0;  // where the line entered the current cell (m)
  // At most the steps between the two ends (rounding near the end cell).
  for (int left = std::abs(ex - ray.ix) + std::abs(ey - ray.iy);
       left > 0 && (ray.ix != ex || ray.iy != ey); --left) {
    LocalCell& cell = out.at(ray.ix, ray.iy);
    if (entered <= len) cell.space = std::max(cell.space, value);
    if (entered < count.pass_len) ++cell.passes;
    entered = ray.next();
    ray.step();
  }
  LocalCell& cell = out.at(ray.ix, ray.iy);
  if (entered <= len) cell.space = std::max(cell.space, value);
  LocalCell& end = ray.ix == ex && ray.iy == ey ? cell : out.at(ex, ey);
  if (count.hit)
    ++end.hits;
  else if (entered < count.pass_len)
    ++end.passes;
  while (ray.next() <= len) {  // the rest of traverse()'s cells
    ray.step();
    float& space = out.at(ray.ix, ray.iy).space;
    space = std::max(space, value);
  }
}

}  // namespace fuzzy_slam
