#include "fuzzy_slam/local_map_builder.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace fuzzy_slam {

LocalMapBuilder::LocalMapBuilder(const ConfidenceModel& model, LocalMapOptions options)
    : model_(model), options_(options) {
  if (!(options_.resolution > 0))
    throw std::invalid_argument("local map: resolution must be > 0 (m)");
  if (!(options_.max_range_clear_distance >= 0))
    throw std::invalid_argument("local map: max_range_clear_distance must be >= 0 (m)");
  if (!(options_.space_max_range >= 0))
    throw std::invalid_argument("local map: space_max_range must be >= 0 (m)");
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
    pts.push_back(
        {{rho * std::cos(phi), rho * std::sin(phi)}, w, static_cast<float>(scan.beamTime(k))});
  }
  return pts;
}

void LocalMapBuilder::build(const Scan& scan, const Pose2D& pose, LocalFuzzyMap& out) const {
  const double clear = options_.max_range_clear_distance;
  const double res = options_.resolution;
  const double dt = model_.deltaTheta(scan.angle_increment);
  // The box the readings reach, so the map finds its tiles by a table.
  double x0 = pose.x, x1 = pose.x, y0 = pose.y, y1 = pose.y;
  for (size_t k = 0; k < scan.ranges.size(); ++k) {
    const Reading kind = classify(scan, k);
    double reach;
    if (kind == Reading::Hit)
      reach = scan.ranges[k] + model_.deltaR(scan.ranges[k]);
    else if (kind == Reading::MaxRange && clear > 0)
      reach = std::min(clear, scan.range_max > 0 ? scan.range_max : clear);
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

  for (size_t k = 0; k < scan.ranges.size(); ++k) {
    const Reading kind = classify(scan, k);
    if (kind == Reading::Invalid) continue;
    const double phi = scan.angle(k);
    if (kind == Reading::Hit) {
      const double rho = scan.ranges[k];
      addSpace(rho, phi, scan.angle_increment, dt, false, pose, out);
      addObstacle(rho, phi, dt, pose, out);
    } else if (clear > 0) {
      addSpace(std::min(clear, scan.range_max > 0 ? scan.range_max : clear), phi,
               scan.angle_increment, dt, true, pose, out);
    }
  }
}

// Eq. (2) over the reading's support (and eq. (3) where it overlaps it) |r - rho| <= dr, |theta -
// phi| <= dtheta, sampled on a polar lattice symmetric about the peak, so that the peak (rho, phi)
// itself is a sample: its cell receives exactly K(rho).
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

// Eq. (3): the free cone from the sensor to rho - dr (value = the angular
// factor). The parabolic rise to 0 at rho is drawn by addObstacle's lattice.
void LocalMapBuilder::addSpace(double rho, double phi, double beam_step, double dt, bool max_range,
                               const Pose2D& pose, LocalFuzzyMap& out) const {
  const double res = options_.resolution;
  const double dr = max_range ? 0.0 : model_.deltaR(rho);
  double r_end = max_range ? rho : rho - dr;  // end of the full-confidence cone
  if (options_.space_max_range > 0) r_end = std::min(r_end, options_.space_max_range);
  const double inv = 1.0 / res;
  const double a0 = pose.theta + phi;
  // Every cell crossed by the line at angle a up to r_end gets `value`
  // (grid traversal, Amanatides & Woo): no cell the line clips is missed.
  auto traverse = [&](double a, double len, float value) {
    const double c = std::cos(a), s = std::sin(a);
    int ix = static_cast<int>(std::floor(pose.x * inv)),
        iy = static_cast<int>(std::floor(pose.y * inv));
    const int sx = c > 0 ? 1 : -1, sy = s > 0 ? 1 : -1;
    const double big = std::numeric_limits<double>::infinity();
    const double tdx = c != 0 ? res / std::abs(c) : big, tdy = s != 0 ? res / std::abs(s) : big;
    double tx =
        c != 0 ? ((sx > 0 ? (ix + 1) * res - pose.x : pose.x - ix * res) / std::abs(c)) : big;
    double ty =
        s != 0 ? ((sy > 0 ? (iy + 1) * res - pose.y : pose.y - iy * res) / std::abs(s)) : big;
    while (true) {
      float& cell = out.at(ix, iy).space;
      cell = std::max(cell, value);
      if (tx < ty) {
        if (tx > len) break;
        tx += tdx, ix += sx;
      } else {
        if (ty > len) break;
        ty += tdy, iy += sy;
      }
    }
  };
  if (r_end > 0) {
    // P = 1 on the centre line, and lines every half beam step across the
    // cone (value = the angular factor there). With the neighbouring beams'
    // lines this keeps every cell of the union (eq. 6) within 0.25 of its
    // supremum whatever the cone's width, at one grid traversal per line.
    traverse(a0, r_end, 1.f);
    const double half_step = std::abs(beam_step) > 0 ? 0.5 * std::abs(beam_step) : 0.5 * dt;
    for (int j = 1; j * half_step < dt; ++j) {
      const float value = static_cast<float>(ConfidenceModel::angularFactor(j * half_step, dt));
      traverse(a0 + j * half_step, r_end, value);
      traverse(a0 - j * half_step, r_end, value);
    }
  }
}

}  // namespace fuzzy_slam
