#include "fuzzy_slam/pose_branch_and_bound.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace fuzzy_slam {

TranslationMask freeTranslations(const FuzzyGrid& map, int min_ix, int min_iy, int max_ix,
                                 int max_iy) {
  TranslationMask f;
  f.i0 = min_ix, f.j0 = min_iy;
  f.width = max_ix - min_ix + 1, f.height = max_iy - min_iy + 1;
  f.cells.assign(static_cast<size_t>(f.width) * f.height, 0);
  const float u = static_cast<float>(map.unknownLevel());
  map.forEachCell(Layer::Combined, [&](int ix, int iy, float val, bool known) {
    if (known && val < u && ix >= min_ix && iy >= min_iy && ix <= max_ix && iy <= max_iy)
      f.cells[static_cast<size_t>(iy - min_iy) * f.width + (ix - min_ix)] = 1;
  });
  return f;
}

TranslationMask windowTranslations(double x, double y, double xy, double resolution) {
  TranslationMask f;
  f.i0 = static_cast<int>(std::floor((x - xy) / resolution));
  f.j0 = static_cast<int>(std::floor((y - xy) / resolution));
  f.width = static_cast<int>(std::floor((x + xy) / resolution)) - f.i0 + 1;
  f.height = static_cast<int>(std::floor((y + xy) / resolution)) - f.j0 + 1;
  f.cells.assign(static_cast<size_t>(f.width) * f.height, 1);
  return f;
}

double headingStep(const std::vector<WeightedPoint>& points, double resolution) {
  double r2 = 0.0;
  for (const WeightedPoint& wp : points) r2 += wp.p.x * wp.p.x + wp.p.y * wp.p.y;
  const double range = std::max(1.0, std::sqrt(r2 / std::max<size_t>(points.size(), 1)));
  return std::atan2(resolution, range);
}

BoundLevels::BoundLevels(const FuzzyGrid& map, int min_ix, int min_iy, int max_ix, int max_iy,
                         int top, Layer layer, TranslationMask searched)
    : pyramid(map, min_ix, min_iy, max_ix, max_iy, 0, layer) {
  // Zero cells around the box, so that a clamped read beyond it reads 0.
  const int pad = (1 << top) + 3;
  origin_i = min_ix - pad, origin_j = min_iy - pad;
  width = max_ix + 3 - origin_i, height = max_iy + 3 - origin_j;
  const size_t n = static_cast<size_t>(width) * height;
  // Quantized first (ceil(255 v) is monotonic, so it commutes with the maxima).
  std::vector<uint8_t> v(n, 0);
  {
    const DenseLayer d = map.crop(layer, min_ix, min_iy, max_ix - min_ix + 1, max_iy - min_iy + 1);
    for (int y = 0; y < d.height; ++y)
      for (int x = 0; x < d.width; ++x)
        v[static_cast<size_t>(y + pad) * width + (x + pad)] =
            static_cast<uint8_t>(std::ceil(std::min(d.at(x, y), 1.f) * 255.f));
  }
  // The max of cells a and a + shift along rows, then along columns.
  auto maxShift = [&](int shift) {
    for (int y = 0; y < height; ++y) {
      uint8_t* row = &v[static_cast<size_t>(y) * width];
      for (int x = 0; x + shift < width; ++x) row[x] = std::max(row[x], row[x + shift]);
    }
    for (int y = 0; y + shift < height; ++y) {
      uint8_t* row = &v[static_cast<size_t>(y) * width];
      const uint8_t* next = row + static_cast<size_t>(shift) * width;
      for (int x = 0; x < width; ++x) row[x] = std::max(row[x], next[x]);
    }
  };
  // Level 0: [a, a + 2] (two shifts by 1), not kept; level k: level k - 1's window at a
  // and at a + 2^(k - 1), [a, a + 2^k + 1].
  bounds.assign(static_cast<size_t>(top) + 1, {});
  maxShift(1);
  maxShift(1);
  for (int k = 1; k <= top; ++k) {
    maxShift(1 << (k - 1));
    bounds[static_cast<size_t>(k)] = v;
  }
  // The masks: level 0 the translations searched, each level the OR of the 2 x 2 below.
  free.resize(static_cast<size_t>(top) + 1);
  free[0] = std::move(searched);
  for (int k = 1; k <= top; ++k) {
    const TranslationMask& f = free[static_cast<size_t>(k - 1)];
    TranslationMask& c = free[static_cast<size_t>(k)];
    c.i0 = f.i0 >> 1, c.j0 = f.j0 >> 1;
    c.width = ((f.i0 + f.width - 1) >> 1) - c.i0 + 1;
    c.height = ((f.j0 + f.height - 1) >> 1) - c.j0 + 1;
    c.cells.assign(static_cast<size_t>(c.width) * c.height, 0);
    for (int j = 0; j < f.height; ++j)
      for (int i = 0; i < f.width; ++i)
        if (f.cells[static_cast<size_t>(j) * f.width + i])
          c.cells[static_cast<size_t>(((f.j0 + j) >> 1) - c.j0) * c.width +
                  (((f.i0 + i) >> 1) - c.i0)] = 1;
  }
}

size_t BoundLevels::bytes() const {
  size_t n = 0;
  for (const TranslationMask& f : free) n += f.cells.size();
  for (const auto& b : bounds) n += b.size();
  return n;
}

PoseSearch::PoseSearch(const BoundLevels& levels, const FuzzyGrid& map,
                       const LoopClosureOptions& loops, const RegistrationOptions& fine,
                       size_t max_bounds, std::vector<WeightedPoint> points,
                       std::vector<double> headings, uint64_t seed, std::string where,
                       std::string budget)
    : lv_(levels),
      map_(map),
      loops_(loops),
      fine_(fine),
      max_bounds_(max_bounds),
      top_(levels.top()),
      seed_(seed),
      where_(std::move(where)),
      budget_(std::move(budget)),
      sub_(std::move(points)),
      headings_(std::move(headings)) {
  if (sub_.size() < 10) {
    m_.reason = "too few points to search";
    m_.searched = false;
    phase_ = Phase::Done;
    return;
  }
  pts_ = MatchPyramid::prepare(sub_);
  const double inv = 1.0 / map_.resolution();
  turned_.resize(headings_.size());
  for (size_t k = 0; k < headings_.size(); ++k) {
    const double c = std::cos(headings_[k]) * inv, s = std::sin(headings_[k]) * inv;
    std::vector<float>& t = turned_[k];
    t.resize(2 * pts_.x.size());
    for (size_t n = 0; n < pts_.x.size(); ++n) {
      t[n] = static_cast<float>(c * pts_.x[n] - s * pts_.y[n]);
      t[pts_.x.size() + n] = static_cast<float>(s * pts_.x[n] + c * pts_.y[n]);
    }
  }
  // Phase 1 keeps the nodes phase 2 may need: its threshold is at least
  // ambiguity_ratio times a leaf reaching the floor (min_overlap x min_score:
  // the grid score bounds the registration's, unit weights).
  threshold_ = loops_.ambiguity_ratio * floor();
  give_up_ = max_bounds_;
}

Pose2D PoseSearch::poseOf(const Node& n) const {
  const double c = cellSize(n.level);
  return Pose2D(cellI(n) * c, cellJ(n) * c, headings_[n.heading]);
}

// The bound of level `level` >= 1 over the node's translations: each point
// reads the largest value its bilinear reads can blend (BoundLevels::bounds).
double PoseSearch::bound(int level, int heading, int i, int j) const {
  const std::vector<uint8_t>& cells = lv_.bounds[static_cast<size_t>(level)];
  const std::vector<float>& t = turned_[static_cast<size_t>(heading)];
  const size_t n = pts_.x.size();
  // The translation's first cell, as the bilinear read's lower cell index.
  const float tx = static_cast<float>(i * (1 << level) - 0.5 - lv_.origin_i);
  const float ty = static_cast<float>(j * (1 << level) - 0.5 - lv_.origin_j);
  const float hi_u = static_cast<float>(lv_.width - 1), hi_v = static_cast<float>(lv_.height - 1);
  const int w = lv_.width;
  unsigned sum = 0;
  for (size_t k = 0; k < n; ++k) {
    const float u = std::clamp(t[k] + tx, 0.f, hi_u), v = std::clamp(t[n + k] + ty, 0.f, hi_v);
    sum += cells[static_cast<size_t>(v) * w + static_cast<size_t>(u)];
  }
  return sum / (255.0 * n);
}

// Phase 2's nodes: those holding a pose away from the first optimum.
bool PoseSearch::reaches(const Node& n) const {
  const Pose2D p = poseOf(n);
  if (std::abs(normalizeAngleDiff(p.theta - m_.pose.theta)) > loops_.ambiguity_angle) return true;
  if (n.level == 0) return std::hypot(p.x - m_.pose.x, p.y - m_.pose.y) > loops_.ambiguity_distance;
  const double size = cellSize(n.level);
  const double dx = std::max(std::abs(p.x - m_.pose.x), std::abs(p.x + size - m_.pose.x));
  const double dy = std::max(std::abs(p.y - m_.pose.y), std::abs(p.y + size - m_.pose.y));
  return std::hypot(dx, dy) > loops_.ambiguity_distance;
}

void PoseSearch::push(int level, int heading, int i, int j) {
  const TranslationMask& f = lv_.free[static_cast<size_t>(level)];
  if (!f.at(i, j)) return;
  Node n{0.f, static_cast<uint16_t>(i - f.i0), static_cast<uint16_t>(j - f.j0),
         static_cast<uint16_t>(heading), static_cast<uint8_t>(level)};
  if (phase_ == Phase::Second && !reaches(n)) return;
  ++m_.bounds;
  n.bound = static_cast<float>(level == 0 ? lv_.pyramid.score(0, pts_, poseOf(n))
                                          : bound(level, heading, i, j));
  // Every leaf scored raises phase 1's threshold: the optimum scores at
  // least as well, and phase 2 keeps nodes from ambiguity_ratio of it up.
  if (level == 0 && phase_ != Phase::Second)
    threshold_ = std::max(threshold_, loops_.ambiguity_ratio * n.bound);
  // Phase 2 scores only far leaves: the best of them is the second optimum.
  if (level == 0 && phase_ == Phase::Second && n.bound > m_.second_score) {
    m_.second_score = n.bound;
    m_.second_pose = poseOf(n);
  }
  if (n.bound >= threshold_) {
    open_.push_back(n);
    std::push_heap(open_.begin(), open_.end());
  }
}

PoseSearch::Node PoseSearch::pop() {
  std::pop_heap(open_.begin(), open_.end());
  const Node n = open_.back();
  open_.pop_back();
  return n;
}

void PoseSearch::finish(const std::string& reason, bool accepted) {
  m_.reason = reason;
  m_.accepted = accepted;
  phase_ = Phase::Done;
  std::vector<Node>().swap(open_);
}

// The first optimum found: polished by the mapper's registration on the
// strict crop (eq. 8), judged, and phase 2 set up.
void PoseSearch::polish() {
  const RegistrationResult r =
      ScanRegistration(fine_).registerScan(sub_, map_, poseOf(first_), seed_);
  m_.pose = r.pose;
  m_.score = r.score;
  m_.overlap = r.overlap;
  std::copy(r.cov, r.cov + 9, m_.cov);
  m_.evaluations += r.evaluations;
  const std::string failure = loopThresholdFailure(m_.overlap, m_.score, loops_);
  if (!failure.empty()) return finish(failure);
  // Ambiguity over everything searched: the best pose away from the first
  // scoring at least ambiguity_ratio of the better of the polished pose's
  // grid score and the first leaf's (the far leaves are scored on the same
  // lattice).
  m_.best_grid_score = std::max<double>(lv_.pyramid.score(0, pts_, m_.pose), first_.bound);
  threshold_ = loops_.ambiguity_ratio * m_.best_grid_score;
  open_.erase(std::remove_if(open_.begin(), open_.end(),
                             [&](const Node& n) { return n.bound < threshold_ || !reaches(n); }),
              open_.end());
  open_.shrink_to_fit();
  std::make_heap(open_.begin(), open_.end());
  give_up_ = m_.bounds + max_bounds_;
  phase_ = Phase::Second;
}

bool PoseSearch::run(size_t limit) {
  const size_t stop = limit == 0 ? SIZE_MAX : m_.bounds + limit;
  const TranslationMask& t = lv_.free[static_cast<size_t>(top_)];
  const size_t per_heading = static_cast<size_t>(t.width) * t.height;
  while (phase_ != Phase::Done) {
    if (m_.bounds >= stop) return false;
    if (phase_ == Phase::Top) {
      if (cursor_ == per_heading * headings_.size()) {
        phase_ = Phase::First;
        continue;
      }
      const size_t c = cursor_++;
      const size_t cell = c % per_heading;
      push(top_, static_cast<int>(c / per_heading), t.i0 + static_cast<int>(cell % t.width),
           t.j0 + static_cast<int>(cell / t.width));
      continue;
    }
    const bool second = phase_ == Phase::Second;
    if (open_.empty() || open_.front().bound < (second ? threshold_ : floor())) {
      if (second) {
        finish("accepted", true);
      } else {
        finish("no pose of " + where_ + " reaches min_score on min_overlap of the points");
      }
      continue;
    }
    const Node n = pop();
    if (second && !reaches(n)) continue;
    if (n.level == 0) {
      if (!second) {
        first_ = n;
        polish();
        continue;
      }
      m_.second_pose = poseOf(n);
      m_.second_score = n.bound;
      ambiguous_ = true;
      finish("ambiguous: second optimum " + std::to_string(m_.second_score) + " vs " +
             std::to_string(m_.best_grid_score));
      continue;
    }
    if (m_.bounds >= give_up_) {
      finish((second ? "the ambiguity check spent its budget (" : "the search spent its budget (") +
             budget_ + ")");
      continue;
    }
    const int i = cellI(n), j = cellJ(n);
    for (int dj = 0; dj < 2; ++dj)
      for (int di = 0; di < 2; ++di) push(n.level - 1, n.heading, 2 * i + di, 2 * j + dj);
  }
  return true;
}

}  // namespace fuzzy_slam
