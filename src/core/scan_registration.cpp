#include "fuzzy_slam/scan_registration.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstring>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace fuzzy_slam {

namespace {
template <typename T>
std::vector<T> evenlySpaced(const std::vector<T>& items, size_t n) {
  if (items.size() <= n) return items;
  std::vector<T> out;
  out.reserve(n);
  const double stride = static_cast<double>(items.size()) / n;
  for (size_t i = 0; i < n; ++i) out.push_back(items[static_cast<size_t>(i * stride)]);
  return out;
}
// Neighbouring hits farther apart than this fraction of their range are not
// taken as one surface (a 0.5 deg step meets a wall at 2.5 deg incidence).
constexpr double kSurfaceGapPerRange = 0.2;
// ... nor when the middle one lies farther than this many sample steps (cells)
// off the chord of the other two: a corner, an edge, clutter.
constexpr double kSurfaceStraightness = 0.5;

// The points at `indices`, in their order.
std::vector<WeightedPoint> gather(const std::vector<WeightedPoint>& points,
                                  const std::vector<size_t>& indices) {
  std::vector<WeightedPoint> out;
  out.reserve(indices.size());
  for (const size_t k : indices) out.push_back(points[k]);
  return out;
}

constexpr double kMaxRefineTurn = 1.0 * M_PI / 180.0;  // rad
// The refined pose may lose this fraction of the search's fuzzy overlap: the
// sub-cell optimum of the hits sits within the plateau of the registration layer.
constexpr double kRefineScoreSlack = 0.05;

// Finite-difference Hessian of `cost` at `at` (cost(at) = `at_cost`, steps
// `h`) over its first `n` coordinates; the rest of the matrix is zero.
template <typename Cost>
Eigen::Matrix3d curvature(Cost&& cost, const std::vector<double>& at, double at_cost,
                          const double h[3], int n) {
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  auto J = [&](double a, double b, double c) {
    return cost(std::vector<double>{at[0] + a, at[1] + b, at[2] + c});
  };
  double jp[3], jm[3];
  for (int i = 0; i < n; ++i) {
    double e[3] = {0, 0, 0};
    e[i] = h[i];
    jp[i] = J(e[0], e[1], e[2]);
    e[i] = -h[i];
    jm[i] = J(e[0], e[1], e[2]);
    H(i, i) = (jp[i] - 2 * at_cost + jm[i]) / (h[i] * h[i]);
  }
  for (int i = 0; i < n; ++i)
    for (int k = i + 1; k < n; ++k) {
      double e[3] = {0, 0, 0};
      e[i] = h[i], e[k] = h[k];
      const double jpp = J(e[0], e[1], e[2]);
      H(i, k) = H(k, i) = (jpp - jp[i] - jp[k] + at_cost) / (h[i] * h[k]);
    }
  return H;
}

// Normalized fuzzy overlap: sum_k w_k * M_ref(T p_k) / sum_k w_k, in [0, 1]
// (w_k is the new scan's occupied confidence at its point). T p = (tx + c x -
// s y, ty + s x + c y), in whatever units `sample` reads.
template <typename Sample>
double overlapWith(const std::vector<WeightedPoint>& points, double c, double s, double tx,
                   double ty, Sample&& sample) {
  double num = 0.0, den = 0.0;
  for (const auto& wp : points) {
    num += wp.w * sample(tx + c * wp.p.x - s * wp.p.y, ty + s * wp.p.x + c * wp.p.y);
    den += wp.w;
  }
  return den > 0 ? num / den : 0.0;
}

// Separable Gaussian blur of a dense layer (sigma in cells), in place.
void gaussianBlur(DenseLayer& d, double sigma) {
  if (sigma <= 0 || d.width == 0 || d.height == 0) return;
  const int r = std::max(1, static_cast<int>(std::ceil(2.5 * sigma)));
  std::vector<float> k(2 * r + 1);
  float sum = 0.f;
  for (int i = -r; i <= r; ++i) sum += k[i + r] = std::exp(-0.5 * i * i / (sigma * sigma));
  for (auto& v : k) v /= sum;
  std::vector<float> tmp(d.data.size());
  const int w = d.width, h = d.height;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float acc = 0.f;
      for (int i = -r; i <= r; ++i) {
        const int xx = std::clamp(x + i, 0, w - 1);
        acc += k[i + r] * d.data[static_cast<size_t>(y) * w + xx];
      }
      tmp[static_cast<size_t>(y) * w + x] = acc;
    }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float acc = 0.f;
      for (int i = -r; i <= r; ++i) {
        const int yy = std::clamp(y + i, 0, h - 1);
        acc += k[i + r] * tmp[static_cast<size_t>(yy) * w + x];
      }
      d.data[static_cast<size_t>(y) * w + x] = acc;
    }
}
}  // namespace

std::vector<WeightedPoint> uniformSubsample(const std::vector<WeightedPoint>& points, size_t n) {
  return evenlySpaced(points, n);
}

ScanRegistration::ScanRegistration(RegistrationOptions options) : options_(options) {}

double ScanRegistration::overlapScore(const std::vector<WeightedPoint>& points,
                                      const DenseLayer& layer, const Pose2D& pose) {
  return overlapWith(points, std::cos(pose.theta), std::sin(pose.theta), pose.x, pose.y,
                     [&](double x, double y) { return layer.sampleBilinear(x, y); });
}

double ScanRegistration::overlapScore(const std::vector<WeightedPoint>& points,
                                      const GridWindow& window, const Pose2D& pose) {
  return overlapScore(OverlapPoints(points), window, pose);
}

OverlapPoints::OverlapPoints(const std::vector<WeightedPoint>& points) {
  x.reserve(points.size()), y.reserve(points.size()), w.reserve(points.size());
  for (const WeightedPoint& wp : points) {
    x.push_back(wp.p.x), y.push_back(wp.p.y), w.push_back(wp.w);
    weight_sum += wp.w;
    unit_weights = unit_weights && wp.w == 1.f;
  }
}

double ScanRegistration::overlapScore(const OverlapPoints& points, const GridWindow& window,
                                      const Pose2D& pose) {
  // overlapWith's sum in the window's cell units: the hot loop of
  // registration (hundreds of evaluations of hundreds of points per scan).
  if (!(points.weight_sum > 0)) return 0.0;
  const auto [c, s, tx, ty] = window.cellPose(pose);
  const double *px = points.x.data(), *py = points.y.data(), *pw = points.w.data();
  const size_t n = points.x.size();
  const bool unit = points.unit_weights;
  double num = 0.0;
  auto add = [&](size_t k, double value) { num += unit ? value : pw[k] * value; };
  size_t k = 0;
#if defined(__GNUC__) && defined(__SSE2__)
  // Two points at a time (SSE2's doubles), each lane the scalar code's
  // operations in its order (the same doubles, bit for bit), added to the sum
  // point by point. A pair with a lane whose four cells are not in one array
  // (GridWindow::block) is read point by point.
  using D2 = double __attribute__((vector_size(16)));
  using I2 = int __attribute__((vector_size(8)));
  const D2 zero = {0.0, 0.0}, one = {1.0, 1.0};
  const size_t row = static_cast<size_t>(window.blockRow());
  // A dense window: its cells from cell (0, 0) on, and where a read's four
  // cells lie inside it (u < width - 1 is (int)u + 1 < width for u >= 0).
  const bool dense = window.dense();
  const float* cells = dense ? window.block(0, 0) : nullptr;
  const D2 width = zero + static_cast<double>(row);
  const D2 hi_u = width - one, hi_v = zero + (window.heightCells() - 1.0);
  // The cells a[0], a[1] of lane 0 and b[0], b[1] of lane 1 as the lanes
  // (a[0], b[0]) and (a[1], b[1]).
  auto lanes = [](const float* a, const float* b, D2& first, D2& second) {
    const __m128 t =
        _mm_unpacklo_ps(_mm_loadl_pi(_mm_setzero_ps(), reinterpret_cast<const __m64*>(a)),
                        _mm_loadl_pi(_mm_setzero_ps(), reinterpret_cast<const __m64*>(b)));
    first = _mm_cvtps_pd(t), second = _mm_cvtps_pd(_mm_movehl_ps(t, t));
  };
  for (; k + 2 <= n; k += 2) {
    D2 x, y;
    std::memcpy(&x, px + k, sizeof x);
    std::memcpy(&y, py + k, sizeof y);
    const D2 u = tx + c * x - s * y, v = ty + s * x + c * y;
    const __m128d nonneg = _mm_and_pd(_mm_cmpge_pd(u, zero), _mm_cmpge_pd(v, zero));
    const I2 i = __builtin_convertvector(u, I2), j = __builtin_convertvector(v, I2);
    const D2 di = __builtin_convertvector(i, D2), dj = __builtin_convertvector(j, D2);
    const float *p0, *p1;
    if (dense) {
      // block()'s test and index in both lanes at once (whole numbers, exact).
      const int in = _mm_movemask_pd(
          _mm_and_pd(nonneg, _mm_and_pd(_mm_cmplt_pd(u, hi_u), _mm_cmplt_pd(v, hi_v))));
      const I2 at = __builtin_convertvector(dj * width + di, I2);
      p0 = in & 1 ? cells + at[0] : nullptr, p1 = in & 2 ? cells + at[1] : nullptr;
    } else {
      const int in = _mm_movemask_pd(nonneg);
      p0 = in & 1 ? window.block(i[0], j[0]) : nullptr;
      p1 = in & 2 ? window.block(i[1], j[1]) : nullptr;
    }
    D2 value;
    if (p0 && p1) {
      const D2 fx = u - di, fy = v - dj;
      D2 c00, c10, c01, c11;
      lanes(p0, p1, c00, c10), lanes(p0 + row, p1 + row, c01, c11);
      // bilinearBlend's operations.
      value = (one - fy) * ((one - fx) * c00 + fx * c10) + fy * ((one - fx) * c01 + fx * c11);
    } else {
      value[0] = window.bilinearLocal(u[0], v[0]), value[1] = window.bilinearLocal(u[1], v[1]);
    }
    add(k, value[0]), add(k + 1, value[1]);
  }
#endif
  for (; k < n; ++k)
    add(k, window.bilinearLocal(tx + c * px[k] - s * py[k], ty + s * px[k] + c * py[k]));
  return num / points.weight_sum;
}

GridWindow ScanRegistration::referenceWindow(const std::vector<WeightedPoint>& points,
                                             const FuzzyGrid& reference,
                                             const Pose2D& predicted) const {
  int x0, y0, x1, y1;
  footprint(points, reference, predicted, x0, y0, x1, y1);
  return GridWindow(reference, x0, y0, x1, y1, options_.match_layer);
}

void ScanRegistration::footprint(const std::vector<WeightedPoint>& points,
                                 const FuzzyGrid& reference, const Pose2D& predicted, int& ix0,
                                 int& iy0, int& ix1, int& iy1) const {
  // Eq. (9): only the part of the reference that the new scan can overlap at
  // the predicted pose (its footprint grown by the search window) is used.
  double x0 = predicted.x, x1 = predicted.x, y0 = predicted.y, y1 = predicted.y;
  double reach = 0.0;
  for (const auto& wp : points) {
    const Point2D q = predicted.transform(wp.p);
    x0 = std::min(x0, q.x), x1 = std::max(x1, q.x);
    y0 = std::min(y0, q.y), y1 = std::max(y1, q.y);
    reach = std::max(reach, std::hypot(wp.p.x, wp.p.y));
  }
  // Rotation by the angular window moves far points further than the window.
  const double grow = options_.window_xy +
                      reach * std::sin(std::min(options_.window_theta, M_PI / 2)) + options_.margin;
  ix0 = reference.cellIndex(x0 - grow), iy0 = reference.cellIndex(y0 - grow);
  ix1 = reference.cellIndex(x1 + grow), iy1 = reference.cellIndex(y1 + grow);
}

RegistrationReference ScanRegistration::cropReference(const std::vector<WeightedPoint>& points,
                                                      const FuzzyGrid& reference,
                                                      const Pose2D& predicted) const {
  int ix0, iy0, ix1, iy1;
  footprint(points, reference, predicted, ix0, iy0, ix1, iy1);
  RegistrationReference ref;
  ref.sharp = reference.crop(options_.match_layer, ix0, iy0, ix1 - ix0 + 1, iy1 - iy0 + 1);
  ref.occupied = ref.sharp;
  gaussianBlur(ref.occupied, options_.smoothing_sigma_cells);
  return ref;
}

std::vector<WeightedPoint> ScanRegistration::cropPoints(const std::vector<WeightedPoint>& points,
                                                        const GridWindow& reference,
                                                        const Pose2D& predicted) const {
  return gather(points, cropIndices(points, reference, predicted));
}

std::vector<size_t> ScanRegistration::cropIndices(const std::vector<WeightedPoint>& points,
                                                  const GridWindow& reference,
                                                  const Pose2D& predicted) const {
  // Eq. (8): the part of the new scan that, moved by the predicted motion,
  // falls where the reference has seen something.
  std::vector<size_t> kept;
  kept.reserve(points.size());
  // A point counts as landing on seen cells when one lies within
  // crop_tolerance of it (why: RegistrationOptions::crop_tolerance): its own
  // cell, else the offsets of whole cells within that distance.
  const double res = reference.resolution(), tol = options_.crop_tolerance;
  const int r = static_cast<int>(std::ceil(tol / res - 1e-9));
  std::vector<Point2D> offsets;
  for (int dj = -r; dj <= r; ++dj)
    for (int di = -r; di <= r; ++di)
      if ((di || dj) && (di * di + dj * dj) * res * res <= tol * tol + 1e-12)
        offsets.push_back({di * res, dj * res});
  for (size_t k = 0; k < points.size(); ++k) {
    const Point2D q = predicted.transform(points[k].p);
    bool seen = reference.known(q.x, q.y);
    for (size_t i = 0; i < offsets.size() && !seen; ++i)
      seen = reference.known(q.x + offsets[i].x, q.y + offsets[i].y);
    if (seen) kept.push_back(k);
  }
  return kept;
}

ScanRegistration::SurfaceRun ScanRegistration::surfaceRun(const std::vector<WeightedPoint>& points,
                                                          size_t k, double step) const {
  SurfaceRun run;
  // Toward the neighbouring hits when the three lie on one straight surface.
  if (k == 0 || k + 1 >= points.size()) return run;
  const Point2D a = points[k].p, b[2] = {points[k - 1].p, points[k + 1].p};
  const double d[2] = {std::hypot(b[0].x - a.x, b[0].y - a.y),
                       std::hypot(b[1].x - a.x, b[1].y - a.y)};
  const double gap = kSurfaceGapPerRange * std::hypot(a.x, a.y);
  if (d[0] > gap || d[1] > gap) return run;
  const double cx = b[1].x - b[0].x, cy = b[1].y - b[0].y, chord = std::hypot(cx, cy);
  if (!(chord > 0)) return run;
  const double ux = cx / chord, uy = cy / chord;  // along the surface, toward b[1]
  if (std::abs(ux * (a.y - b[0].y) - uy * (a.x - b[0].x)) > kSurfaceStraightness * step) return run;
  // Along the chord's direction (the neighbours' noise averaged), both ways.
  run.ux = ux, run.uy = uy;
  for (int i = 0; i < 2; ++i)
    if (d[i] >= options_.surface_min_gap)
      run.samples[i] = static_cast<int>(std::min(0.5 * d[i], options_.surface_reach) / step);
  return run;
}

SurfacePoints ScanRegistration::surfacePoints(const std::vector<WeightedPoint>& points,
                                              const std::vector<size_t>& kept, double step) const {
  SurfacePoints out;
  for (const size_t k : kept) {
    const Point2D a = points[k].p;
    out.begin.push_back(static_cast<uint32_t>(out.x.size()));
    out.x.push_back(a.x), out.y.push_back(a.y);
    out.w.push_back(options_.confidence_weights ? points[k].w : 1.f);
    out.weight_sum += out.w.back();
    const SurfaceRun run = surfaceRun(points, k, step);
    for (int i = 0; i < 2; ++i) {
      const double sign = i == 0 ? -1.0 : 1.0;
      for (int j = 1; j <= run.samples[i]; ++j)
        out.x.push_back(a.x + sign * j * step * run.ux),
            out.y.push_back(a.y + sign * j * step * run.uy);
    }
    out.read_along += run.any();
  }
  out.begin.push_back(static_cast<uint32_t>(out.x.size()));
  return out;
}

size_t ScanRegistration::surfaceReadCount(const std::vector<WeightedPoint>& points,
                                          const std::vector<size_t>& kept, double step) const {
  size_t n = 0;
  for (const size_t k : kept) n += surfaceRun(points, k, step).any();
  return n;
}

double ScanRegistration::overlapScore(const SurfacePoints& points, const GridWindow& window,
                                      const Pose2D& pose) {
  if (!(points.weight_sum > 0)) return 0.0;
  const auto [c, s, tx, ty] = window.cellPose(pose);
  double num = 0.0;
  for (size_t k = 0; k + 1 < points.begin.size(); ++k) {
    double best = 0.0;
    for (uint32_t i = points.begin[k]; i < points.begin[k + 1]; ++i) {
      const double x = points.x[i], y = points.y[i];
      best = std::max(best, window.bilinearLocal(tx + c * x - s * y, ty + s * x + c * y));
    }
    num += points.w[k] * best;
  }
  return num / points.weight_sum;
}

Pose2D ScanRegistration::refineOnHits(const std::vector<WeightedPoint>& points,
                                      const GridWindow& window, const Pose2D& start) const {
  // The registration layer knows a wall only to the cell (its plateau is a cell
  // or more wide); the map's mean hit per cell knows where in the cell the
  // wall was seen. Gauss-Newton on the distances from each point to the
  // nearest mean hit among the 3 x 3 cells around it moves the pose within
  // that plateau, to the sub-cell position the hits agree on.
  const double inv = 1.0 / window.resolution();
  const double max_d2 = options_.hit_match_distance * options_.hit_match_distance;
  Pose2D pose = start;
  for (int it = 0; it < options_.hit_refine_iterations; ++it) {
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    size_t paired = 0;
    const double c = std::cos(pose.theta), s = std::sin(pose.theta);
    for (const auto& wp : points) {
      const double qx = pose.x + c * wp.p.x - s * wp.p.y, qy = pose.y + s * wp.p.x + c * wp.p.y;
      const int i = static_cast<int>(std::floor(qx * inv)),
                j = static_cast<int>(std::floor(qy * inv));
      double best = max_d2;
      Point2D m, mm;
      bool found = false;
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di)
          if (window.hitMean(i + di, j + dj, mm)) {
            const double d2 = (mm.x - qx) * (mm.x - qx) + (mm.y - qy) * (mm.y - qy);
            if (d2 < best) best = d2, m = mm, found = true;
          }
      if (!found) continue;
      ++paired;
      // Residual q - m, Jacobian [I | dq/dtheta] with dq/dtheta = (-(qy - y), qx - x).
      const double rx = qx - m.x, ry = qy - m.y;
      const double jx = -(qy - pose.y), jy = qx - pose.x;
      const double w = wp.w;
      H(0, 0) += w, H(1, 1) += w, H(0, 2) += w * jx, H(1, 2) += w * jy;
      H(2, 2) += w * (jx * jx + jy * jy);
      g(0) += w * rx, g(1) += w * ry, g(2) += w * (jx * rx + jy * ry);
    }
    if (paired < std::max<size_t>(10, points.size() / 3)) return start;
    H(2, 0) = H(0, 2), H(2, 1) = H(1, 2);
    const Eigen::Vector3d d = -H.ldlt().solve(g);
    if (!d.allFinite()) return start;
    pose.x += d(0), pose.y += d(1), pose.theta += d(2);
    if (std::abs(d(0)) + std::abs(d(1)) < 1e-4 && std::abs(d(2)) < 1e-5) break;
  }
  return pose;
}

RegistrationResult ScanRegistration::registerScan(const std::vector<WeightedPoint>& points,
                                                  const FuzzyGrid& reference,
                                                  const Pose2D& predicted, uint64_t seed) const {
  RegistrationResult res;
  res.pose = predicted;
  if (points.empty()) {
    res.failure = "no valid readings to register";
    return res;
  }
  if (reference.empty()) {
    res.failure = "empty reference map";
    return res;
  }
  // Eq. (9): the reference is read through a window over the new scan's
  // predicted footprint (a dense, smoothed copy of it when smoothing is on);
  // eq. (8): only the points that land on cells the reference has seen.
  const bool smooth = options_.smoothing_sigma_cells > 0;
  const GridWindow window = referenceWindow(points, reference, predicted);
  RegistrationReference ref;
  if (smooth) ref = cropReference(points, reference, predicted);
  std::vector<size_t> kept = cropIndices(points, window, predicted);
  res.overlap = static_cast<double>(kept.size()) / points.size();
  if (res.overlap < options_.min_overlap || kept.size() < 5) {
    res.failure = "too little overlap with the reference (" + std::to_string(kept.size()) + " of " +
                  std::to_string(points.size()) + " points on known cells)";
    return res;
  }
  if (options_.max_points > 0) kept = evenlySpaced(kept, static_cast<size_t>(options_.max_points));
  std::vector<WeightedPoint> pts = gather(points, kept);
  if (!options_.confidence_weights)
    for (WeightedPoint& wp : pts) wp.w = 1.f;
  res.points = pts.size();
  const OverlapPoints scored(pts);
  // Surface reads (RegistrationOptions::surface_reach), a sample per cell:
  // made here when they score the search, else only when the flatness test
  // at its optimum reads them.
  const bool surface = options_.surface_reach > 0;
  const bool surface_search = surface && options_.surface_reads_in_search;
  const SurfacePoints surfaced =
      surface_search ? surfacePoints(points, kept, reference.resolution()) : SurfacePoints();
  auto sharpScore = [&](const Pose2D& p) {
    return surface_search ? overlapScore(surfaced, window, p) : overlapScore(scored, window, p);
  };

  auto poseOf = [&](const std::vector<double>& d) {
    return Pose2D(predicted.x + d[0], predicted.y + d[1], predicted.theta + d[2]);
  };
  const double wx = options_.window_xy, wt = options_.window_theta;
  CuckooOptions co = options_.cuckoo;
  co.seed = seed;
  const CuckooSearch cs(co);
  const double pw = options_.prior_weight;
  auto prior = [&](const std::vector<double>& d) {
    return pw * ((d[0] * d[0] + d[1] * d[1]) / (wx * wx) + d[2] * d[2] / (wt * wt));
  };
  const CuckooResult cr = cs.minimize(
      [&](const std::vector<double>& d) {
        const Pose2D p = poseOf(d);
        return -(smooth ? overlapScore(pts, ref.occupied, p) : sharpScore(p)) + prior(d);
      },
      {-wx, -wx, -wt}, {wx, wx, wt}, {0.0, 0.0, 0.0});
  res.evaluations = cr.evaluations;
  std::vector<double> best = cr.best;

  // Short refinement on the sharp layer: coordinate descent, halving steps.
  auto sharpCost = [&](const std::vector<double>& d) {
    ++res.evaluations;
    return -sharpScore(poseOf(d)) + prior(d);
  };
  double best_cost = sharpCost(best);
  if (options_.refine_evaluations > 0) {
    double step[3] = {reference.resolution() * 0.5, reference.resolution() * 0.5,
                      0.5 * M_PI / 180.0};
    int budget = options_.refine_evaluations;
    while (budget > 0 && step[0] > reference.resolution() * 0.03) {
      bool improved = false;
      for (int d = 0; d < 3 && budget > 0; ++d)
        for (int sgn = -1; sgn <= 1 && budget > 0; sgn += 2) {
          std::vector<double> t = best;
          t[d] += sgn * step[d];
          const double c = sharpCost(t);
          --budget;
          if (c < best_cost) {
            best_cost = c;
            best = t;
            improved = true;
          }
        }
      if (!improved)
        for (double& s : step) s *= 0.5;
    }
  }
  if (options_.hit_refine_iterations > 0) {
    // The sub-cell refinement may only polish the search's optimum: it must
    // stay within a pairing distance of it and keep its fuzzy overlap.
    const Pose2D from = poseOf(best);
    const Pose2D r = refineOnHits(pts, window, from);
    const std::vector<double> cand = {r.x - predicted.x, r.y - predicted.y,
                                      normalizeAngleDiff(r.theta - predicted.theta)};
    const bool near = std::hypot(r.x - from.x, r.y - from.y) <= options_.hit_match_distance &&
                      std::abs(normalizeAngleDiff(r.theta - from.theta)) <= kMaxRefineTurn;
    if (near) {
      const double c = sharpCost(cand);
      if (c <= best_cost + kRefineScoreSlack * std::abs(best_cost)) best = cand, best_cost = c;
    }
  }
  res.pose = poseOf(best);
  res.score = sharpScore(res.pose);

  // Covariance from the curvature of the cost 1 - score at the optimum
  // (finite differences), scaled by the residual misfit per point.
  const double h[3] = {reference.resolution(), reference.resolution(), 1.0 * M_PI / 180.0};
  const double j0 = 1.0 + best_cost;
  const Eigen::Matrix3d H =
      curvature([&](const std::vector<double>& t) { return 1.0 + sharpCost(t); }, best, j0, h, 3);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(H);
  Eigen::Vector3d ev = es.eigenvalues();
  // A flat direction (a corridor) must show as a large variance, not a crash.
  const double floor_curv[3] = {1e-2, 1e-2, 1e-2};
  for (int i = 0; i < 3; ++i) ev[i] = std::max(ev[i], floor_curv[i]);
  const double sigma2 = std::max(j0, 0.05) / static_cast<double>(pts.size());
  Eigen::Matrix3d cov =
      sigma2 * es.eigenvectors() * ev.cwiseInverse().asDiagonal() * es.eigenvectors().transpose();
  cov = 0.5 * (cov + cov.transpose()).eval();  // V D V^T is symmetric only to rounding
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) res.cov[i * 3 + k] = cov(i, k);
  auto surfacesEnough = [&] {
    const size_t along = surface_search ? surfaced.read_along
                         : surface      ? surfaceReadCount(points, kept, reference.resolution())
                                        : 0;
    return along >= options_.flatness_min_surface_share * static_cast<double>(pts.size());
  };
  if (options_.degenerate_curvature_ratio > 0 && surfacesEnough()) {
    // A direction of translation the score hardly curves along says nothing
    // of the motion there: keep the prediction's component along it. Read
    // point by point, the hit blobs of a wall seen at grazing incidence curve
    // the score toward where they were drawn from; read along the surfaces
    // they do not.
    Eigen::Matrix2d Ht = H.topLeftCorner<2, 2>();
    if (surface && !surface_search) {
      const SurfacePoints along = surfacePoints(points, kept, reference.resolution());
      auto surfaceCost = [&](const std::vector<double>& t) {
        ++res.evaluations;
        return 1.0 - overlapScore(along, window, poseOf(t)) + prior(t);
      };
      Ht = curvature(surfaceCost, best, surfaceCost(best), h, 2).topLeftCorner<2, 2>();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> et(Ht);
    const Eigen::Vector2d ct = et.eigenvalues();
    if (ct[0] < options_.degenerate_curvature_ratio * ct[1]) {
      const Eigen::Vector2d v = et.eigenvectors().col(0);
      const double along = v[0] * best[0] + v[1] * best[1];
      best[0] -= along * v[0], best[1] -= along * v[1];
      res.pose = poseOf(best);
      res.score = sharpScore(res.pose);
    }
  }

  if (res.score < options_.min_score) {
    res.failure = "registration score " + std::to_string(res.score) + " below min_score " +
                  std::to_string(options_.min_score);
    return res;
  }
  res.ok = true;
  return res;
}

}  // namespace fuzzy_slam
