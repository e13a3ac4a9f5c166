#include "fuzzy_slam/parameter_table.h"

#include <cmath>
#include <cstdio>
#include <functional>
#include <stdexcept>
#include <type_traits>
#include <utility>

namespace fuzzy_slam {

// ------------------------------------------------------------ ranges, errors

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// A bound as written in the range text: pi and its simple fractions by name.
std::string bound(double b) {
  if (std::isinf(b)) return b > 0 ? "inf" : "-inf";
  if (b == M_PI) return "pi";
  if (b == M_PI / 2) return "pi/2";
  if (b == M_PI / 4) return "pi/4";
  return parameterNumber(b);
}

ParameterRange anyValue() {
  return {};
}
ParameterRange above(double lo) {
  return {lo, kInf, true, true};
}
ParameterRange atLeast(double lo) {
  return {lo, kInf, false, true};
}
ParameterRange closed(double lo, double hi) {
  return {lo, hi, false, false};
}
ParameterRange open(double lo, double hi) {
  return {lo, hi, true, true};
}
ParameterRange closedOpen(double lo, double hi) {
  return {lo, hi, false, true};
}
ParameterRange openClosed(double lo, double hi) {
  return {lo, hi, true, false};
}

}  // namespace

bool ParameterRange::contains(double v) const {
  if (std::isnan(v)) return false;
  const bool lo_ok = min_open ? v > min : v >= min;
  const bool hi_ok = max_open ? v < max : v <= max;
  return lo_ok && hi_ok;
}

std::string ParameterRange::text() const {
  if (std::isinf(min) && std::isinf(max)) return "any";
  return std::string(min_open ? "(" : "[") + bound(min) + ", " + bound(max) +
         (max_open ? ")" : "]");
}

std::string parameterNumber(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.10g", v);
  return buf;
}

void throwParameterError(const std::string& name, const std::string& why) {
  throw std::invalid_argument("parameter '" + name + "': " + why);
}

void requireNotBelow(const char* name, long long value, const char* other_name, long long other) {
  if (value < other)
    throwParameterError(name, std::to_string(value) + " is below " + other_name + " (" +
                                  std::to_string(other) + ")");
}

template <typename Options>
void Parameter<Options>::check(double v, int index) const {
  if (range.contains(v)) return;
  const std::string what =
      index < 0 ? parameterNumber(v)
                : "element " + std::to_string(index) + " (" + parameterNumber(v) + ")";
  throwParameterError(name,
                      what + " is out of range " + range.text() + (unit.empty() ? "" : " " + unit));
}

template <typename Options>
void Parameter<Options>::checkField(const Options& o) const {
  // The accessors hand out references for writing too; they are only read here.
  Options& m = const_cast<Options&>(o);
  switch (kind) {
    case ParameterKind::Real:
      check(real(m));
      break;
    case ParameterKind::Integer:
      check(static_cast<double>(get_integer(o)));
      break;
    case ParameterKind::RealList: {
      const std::vector<double>& values = list(m);
      for (size_t i = 0; i < values.size(); ++i) check(values[i], static_cast<int>(i));
      break;
    }
    case ParameterKind::Boolean:
    case ParameterKind::Choice:
      break;
  }
}

template <typename Options>
void Parameter<Options>::choose(Options& o, const std::string& value) const {
  for (const auto& c : choices) {
    if (c == value) {
      set_choice(o, value);
      return;
    }
  }
  std::string known;
  for (const auto& c : choices) known += (known.empty() ? "" : ", ") + c;
  throwParameterError(name, "'" + value + "' is not one of " + known);
}

template struct Parameter<SensorProfile>;
template struct Parameter<LocalMapOptions>;
template struct Parameter<RegistrationOptions>;
template struct Parameter<CuckooOptions>;
template struct Parameter<LoopClosureOptions>;
template struct Parameter<OccupancyRule>;
template struct Parameter<OdometryErrorModel>;
template struct Parameter<QualityOptions>;
template struct Parameter<RelocalizationOptions>;
template struct Parameter<MapperOptions>;

// ------------------------------------------------------------ table building

namespace {

// Appends entries to a table of `Options`; `field` is a member pointer or a
// callable Options& -> T& (for a field of a nested struct).
template <typename Options>
class TableBuilder {
 public:
  template <typename Field>
  void real(std::string name, std::string unit, ParameterRange range, Field field,
            std::string description) {
    Parameter<Options> p =
        entry(std::move(name), std::move(unit), std::move(description), ParameterKind::Real, range);
    p.real = [field](Options& o) -> double& { return std::invoke(field, o); };
    table_.push_back(std::move(p));
  }

  template <typename Field>
  void integer(std::string name, ParameterRange range, Field field, std::string description) {
    using T = std::remove_reference_t<std::invoke_result_t<Field, Options&>>;
    static_assert(std::is_integral_v<T>);
    Parameter<Options> p =
        entry(std::move(name), "", std::move(description), ParameterKind::Integer, range);
    // An unsigned value beyond long long reads as the largest long long (out
    // of no range here, and more than any field holds from text).
    p.get_integer = [field](const Options& o) {
      const T v = std::invoke(field, const_cast<Options&>(o));
      if constexpr (std::is_unsigned_v<T>)
        if (v > static_cast<T>(std::numeric_limits<long long>::max()))
          return std::numeric_limits<long long>::max();
      return static_cast<long long>(v);
    };
    p.set_integer = [field](Options& o, long long v) { std::invoke(field, o) = static_cast<T>(v); };
    p.integer_max = std::numeric_limits<T>::max() > std::numeric_limits<long long>::max()
                        ? std::numeric_limits<long long>::max()
                        : static_cast<long long>(std::numeric_limits<T>::max());
    table_.push_back(std::move(p));
  }

  template <typename Field>
  void flag(std::string name, Field field, std::string description) {
    Parameter<Options> p =
        entry(std::move(name), "", std::move(description), ParameterKind::Boolean, anyValue());
    p.flag = [field](Options& o) -> bool& { return std::invoke(field, o); };
    table_.push_back(std::move(p));
  }

  template <typename Field>
  void list(std::string name, std::string unit, ParameterRange range, Field field,
            std::string description) {
    Parameter<Options> p = entry(std::move(name), std::move(unit), std::move(description),
                                 ParameterKind::RealList, range);
    p.list = [field](Options& o) -> std::vector<double>& { return std::invoke(field, o); };
    table_.push_back(std::move(p));
  }

  void choice(std::string name, std::vector<std::string> choices,
              std::function<std::string(const Options&)> get,
              std::function<void(Options&, const std::string&)> set, std::string description) {
    Parameter<Options> p =
        entry(std::move(name), "", std::move(description), ParameterKind::Choice, anyValue());
    p.choices = std::move(choices);
    p.get_choice = std::move(get);
    p.set_choice = std::move(set);
    table_.push_back(std::move(p));
  }

  std::vector<Parameter<Options>> take() { return std::move(table_); }

 private:
  static Parameter<Options> entry(std::string name, std::string unit, std::string description,
                                  ParameterKind kind, ParameterRange range) {
    Parameter<Options> p;
    p.name = std::move(name);
    p.unit = std::move(unit);
    p.description = std::move(description);
    p.kind = kind;
    p.range = range;
    return p;
  }

  std::vector<Parameter<Options>> table_;
};

// The entries of a table of `Sub` as entries of MapperOptions, `sub` giving
// the Sub inside MapperOptions.
template <typename Sub, typename SubOf>
void appendAs(std::vector<MapperParameter>& out, const std::vector<Parameter<Sub>>& table,
              SubOf sub) {
  auto in = [sub](const MapperOptions& o) -> Sub& {
    return std::invoke(sub, const_cast<MapperOptions&>(o));
  };
  for (const Parameter<Sub>& p : table) {
    MapperParameter m;
    m.name = p.name;
    m.unit = p.unit;
    m.description = p.description;
    m.kind = p.kind;
    m.range = p.range;
    m.choices = p.choices;
    m.integer_max = p.integer_max;
    if (p.real) m.real = [f = p.real, in](MapperOptions& o) -> double& { return f(in(o)); };
    if (p.list)
      m.list = [f = p.list, in](MapperOptions& o) -> std::vector<double>& { return f(in(o)); };
    if (p.flag) m.flag = [f = p.flag, in](MapperOptions& o) -> bool& { return f(in(o)); };
    if (p.get_integer)
      m.get_integer = [f = p.get_integer, in](const MapperOptions& o) { return f(in(o)); };
    if (p.set_integer)
      m.set_integer = [f = p.set_integer, in](MapperOptions& o, long long v) { f(in(o), v); };
    if (p.get_choice)
      m.get_choice = [f = p.get_choice, in](const MapperOptions& o) { return f(in(o)); };
    if (p.set_choice)
      m.set_choice = [f = p.set_choice, in](MapperOptions& o, const std::string& v) {
        f(in(o), v);
      };
    out.push_back(std::move(m));
  }
}

// --- sensor model (eqs. 1-4)
std::vector<Parameter<SensorProfile>> buildSensor() {
  using O = SensorProfile;
  TableBuilder<O> t;
  t.choice(
      "sensor/profile", sensorProfileNames(), [](const O& p) { return p.name; },
      [](O& p, const std::string& v) { p = sensorProfile(v); },
      "Sensor profile (auto: from the first scans' angular step, field of view and range_max); "
      "sets every sensor/* field, applied before the other sensor/* parameters");
  t.real("sensor/delta_r_abs", "m", above(0), &O::delta_r_abs,
         "Range accuracy below delta_r_switch (eq. 1)");
  t.real("sensor/delta_r_rel", "", atLeast(0), &O::delta_r_rel,
         "Range accuracy as a fraction of the range beyond delta_r_switch");
  t.real("sensor/delta_r_switch", "m", atLeast(0), &O::delta_r_switch,
         "Range where the relative accuracy takes over (0: max of both)");
  t.real("sensor/delta_theta", "rad", closedOpen(0, M_PI / 4), &O::delta_theta,
         "Half-width of a reading's angular support (eq. 2; 0: the scan's angular step)");
  t.real("sensor/range_min", "m", atLeast(0), &O::range_min,
         "Readings below are ignored; less than sensor/range_max");
  t.real("sensor/range_max", "m", above(0), &O::range_max,
         "Readings at or beyond are no-return (max range); unless given, a no-return value found "
         "in the first scans counts as no-return too");
  t.list("sensor/k_poly", "", anyValue(), &O::k_poly,
         "K(rho) polynomial coefficients, constant term first (eq. 4)");
  t.real("sensor/k_poly_unit", "m", above(0), &O::k_poly_unit,
         "Unit of rho in k_poly (1e-3: millimetres as in eq. 4)");
  t.list("sensor/k_table_range", "m", atLeast(0), &O::k_table_range,
         "K(rho) table ranges, increasing (overrides k_poly when set)");
  t.list("sensor/k_table_value", "", anyValue(), &O::k_table_value,
         "K(rho) table values, one per k_table_range entry");
  t.real("sensor/k_floor", "", anyValue(), &O::k_floor,
         "Readings with K below this make no obstacle");
  return t.take();
}

// --- local maps (eqs. 5-6)
std::vector<Parameter<LocalMapOptions>> buildLocalMap() {
  using O = LocalMapOptions;
  TableBuilder<O> t;
  t.real("local_map/resolution", "m", closed(0.005, 1.0), &O::resolution,
         "Cell size of the local and global maps");
  t.real("local_map/max_range_clear_distance", "m", atLeast(0), &O::max_range_clear_distance,
         "No-return readings clear free space up to this distance (0: not at all)");
  t.real("local_map/space_max_range", "m", atLeast(0), &O::space_max_range,
         "Free space is drawn up to this range (0: no limit)");
  return t.take();
}

// --- registration (eqs. 8-9)
std::vector<Parameter<RegistrationOptions>> buildRegistration() {
  using O = RegistrationOptions;
  TableBuilder<O> t;
  t.real("registration/window_xy", "m", above(0), &O::window_xy,
         "Half-width of the search box around the prediction");
  t.real("registration/window_theta", "rad", open(0, M_PI), &O::window_theta,
         "Angular half-width of the search box");
  t.real("registration/smoothing_sigma_cells", "cells", atLeast(0), &O::smoothing_sigma_cells,
         "Gaussian smoothing of the reference layer for the search (0: none)");
  t.integer("registration/refine_evaluations", atLeast(0), &O::refine_evaluations,
            "Local refinement budget on the unsmoothed layer (0: off)");
  t.integer("registration/hit_refine_iterations", atLeast(0), &O::hit_refine_iterations,
            "Gauss-Newton iterations of the final sub-cell refinement on the map's mean hits "
            "(0: off)");
  t.real("registration/hit_match_distance", "m", above(0), &O::hit_match_distance,
         "A registration point pairs with a mean hit this close in the refinement");
  t.integer("registration/max_points", atLeast(0), &O::max_points,
            "Registration points kept (uniform subsample; 0: all)");
  t.real("registration/min_overlap", "", closed(0, 1), &O::min_overlap,
         "Fraction of points on known reference cells needed to register");
  t.real("registration/crop_tolerance", "m", closed(0, 1), &O::crop_tolerance,
         "A point takes part when a seen reference cell lies this close to where the "
         "prediction puts it (eq. 8; 0: its own cell)");
  t.flag("registration/confidence_weights", &O::confidence_weights,
         "Weight registration points by their confidence K(rho) (false: all alike)");
  t.real("registration/min_score", "", closed(0, 1), &O::min_score,
         "Normalized fuzzy overlap below which registration fails");
  t.real("registration/margin", "m", atLeast(0), &O::margin,
         "Added around the predicted footprint when cropping");
  t.real("registration/prior_weight", "", atLeast(0), &O::prior_weight,
         "Quadratic pull toward the prediction, in score units at the window edge (0: off)");
  t.real("registration/surface_reach", "m", atLeast(0), &O::surface_reach,
         "A point on a straight surface reads the reference's largest value toward its "
         "neighbouring hits, half-way and at most this far (0: off)");
  t.real("registration/surface_min_gap", "m", atLeast(0), &O::surface_min_gap,
         "Surface reads only toward a neighbouring hit at least this far");
  t.flag("registration/surface_reads_in_search", &O::surface_reads_in_search,
         "Surface reads score the search and the covariance (false: only the flatness test of "
         "degenerate_curvature_ratio, at the point-by-point optimum)");
  t.real("registration/degenerate_curvature_ratio", "", closed(0, 1),
         &O::degenerate_curvature_ratio,
         "Keep the prediction along a direction of translation the score curves less than "
         "this fraction of across it (0: off)");
  t.real("registration/flatness_min_surface_share", "", closed(0, 1),
         &O::flatness_min_surface_share,
         "The flatness test applies only when at least this share of the points read along "
         "surfaces (0: always)");
  return t.take();
}

// --- Cuckoo search of the registration
std::vector<Parameter<CuckooOptions>> buildCuckoo() {
  using O = CuckooOptions;
  TableBuilder<O> t;
  t.integer("cuckoo/nests", atLeast(2), &O::nests, "Cuckoo search population");
  t.real("cuckoo/discovery_rate", "", closed(0, 1), &O::discovery_rate,
         "pa: fraction of nests abandoned per generation");
  t.real("cuckoo/step_scale", "", above(0), &O::step_scale,
         "Levy step scale alpha, relative to the box size");
  t.real("cuckoo/levy_beta", "", openClosed(0, 2), &O::levy_beta,
         "Levy exponent beta (Mantegna's algorithm)");
  t.integer("cuckoo/max_evaluations", atLeast(2), &O::max_evaluations,
            "Cost evaluations per scan (at least cuckoo/nests)");
  t.integer("cuckoo/stall_generations", atLeast(0), &O::stall_generations,
            "Stop after this many generations without improvement (0: off)");
  t.real("cuckoo/stall_tolerance", "", atLeast(0), &O::stall_tolerance,
         "Improvement that counts against stalling");
  return t.take();
}

// --- mapper
std::vector<MapperParameter> buildMapperGroup() {
  using O = MapperOptions;
  TableBuilder<O> t;
  t.choice(
      "mapper/motion_model", motionModelNames(),
      [](const O& o) { return toString(o.motion_model); },
      [](O& o, const std::string& v) { o.motion_model = motionModelFromString(v); },
      "Motion prediction (cmd_vel: the velocity commanded on the cmd_vel topic)");
  t.choice(
      "mapper/mode", {"mapping", "localization"},
      [](const O& o) {
        return std::string(o.mode == MapperMode::Mapping ? "mapping" : "localization");
      },
      [](O& o, const std::string& v) {
        o.mode = v == "mapping" ? MapperMode::Mapping : MapperMode::Localization;
      },
      "mapping, or localization: the map is frozen and every scan is located in it "
      "(relocalized globally at the start and when lost)");
  t.choice(
      "mapper/reference", {"global_map", "previous_scan"},
      [](const O& o) {
        return std::string(o.reference == RegistrationReferenceKind::GlobalMap ? "global_map"
                                                                               : "previous_scan");
      },
      [](O& o, const std::string& v) {
        o.reference = v == "global_map" ? RegistrationReferenceKind::GlobalMap
                                        : RegistrationReferenceKind::PreviousScan;
      },
      "What scans register against: the global map (scan-to-map) or the previous scan");
  t.real("mapper/unknown_level", "", open(0, 1), &O::unknown_level,
         "u of eq. (7): the combined value of unseen cells");
  t.real("mapper/map_update_distance", "m", atLeast(0), &O::map_update_distance,
         "Integrate a scan after this much travel (0: every scan)");
  t.real("mapper/map_update_angle", "rad", atLeast(0), &O::map_update_angle,
         "Integrate a scan after this much turning (0: every scan)");
  t.real("mapper/map_update_range_fraction", "", closedOpen(0, 1), &O::map_update_range_fraction,
         "... and at least this fraction of the median range of the last scan integrated "
         "(0: off)");
  t.integer("mapper/seed", atLeast(0), &O::seed, "Seed of every random choice");
  t.real("mapper/unmeasured_window_xy", "m", above(0), &O::unmeasured_window_xy,
         "Search half-width when the motion is not measured (motion model "
         "constant_velocity, cmd_vel or none)");
  t.real("mapper/unmeasured_window_theta", "rad", open(0, M_PI), &O::unmeasured_window_theta,
         "Angular search half-width when the motion is not measured");
  t.integer("mapper/min_valid_readings", atLeast(0), &O::min_valid_readings,
            "Scans with fewer valid readings are rejected");
  t.integer("mapper/max_consecutive_failures", atLeast(0), &O::max_consecutive_failures,
            "After this many failed registrations in a row the next scan is mapped at its "
            "predicted pose (0: never)");
  t.real("mapper/beyond_map_overlap", "", closedOpen(0, 1), &O::beyond_map_overlap,
         "With odometry, a scan failing with less than this fraction of its points on known "
         "cells is beyond the map and written at once; after a gap it registers from this "
         "overlap on (0: off)");
  t.flag("mapper/odometry_fallback", &O::odometry_fallback,
         "With odometry, place scans by odometry alone while the tracking quality verdict is "
         "failing (registration still judged), from where the odometry carries the pose over "
         "the last odometry_error/stretch when the registrations took it further than it can "
         "drift");
  t.real("mapper/max_prediction_gap", "s", above(0), &O::max_prediction_gap,
         "Velocity-based predictions extrapolate over at most this long");
  t.flag("mapper/deskew", &O::deskew,
         "Fold the robot's turn during a sweep into the scan's beam angles (scans with "
         "a time increment)");
  return t.take();
}

// --- odometry error model: gaps, implausible corrections (odometry_error.h)
std::vector<Parameter<OdometryErrorModel>> buildOdometryError() {
  using O = OdometryErrorModel;
  TableBuilder<O> t;
  t.real("odometry_error/xy_per_m", "m/m", closed(0, 1), &O::xy_per_m,
         "Most position error the odometry makes per metre travelled");
  t.real("odometry_error/theta_per_rad", "rad/rad", closed(0, 1), &O::theta_per_rad,
         "Most heading error per radian turned");
  t.real("odometry_error/theta_per_m", "rad/m", closed(0, M_PI), &O::theta_per_m,
         "Most heading error per metre travelled");
  t.real("odometry_error/slack_xy", "m", atLeast(0), &O::slack_xy,
         "Position error of the last placed pose allowed on top");
  t.real("odometry_error/slack_theta", "rad", closedOpen(0, M_PI), &O::slack_theta,
         "Heading error of the last placed pose allowed on top");
  t.real("odometry_error/stretch", "m", above(0), &O::stretch,
         "Path over which the estimate is held against the odometry");
  return t.take();
}

// --- tracking quality self-check (tracking_quality.h)
std::vector<Parameter<QualityOptions>> buildQuality() {
  using O = QualityOptions;
  TableBuilder<O> t;
  t.integer("quality/window", atLeast(1), &O::window,
            "Registrations judged together (the last this many)");
  t.integer("quality/min_registrations", atLeast(0), &O::min_attempts,
            "Fewer in the window are not judged (at most quality/window)");
  t.real("quality/weak_score", "", closed(0, 1), &O::weak_score,
         "A registration scoring below this counts as weak");
  t.real("quality/warn_failed", "", openClosed(0, 1), &O::warn_failed,
         "Share of failed registrations that makes the verdict degraded (at most fail_failed)");
  t.real("quality/fail_failed", "", openClosed(0, 1), &O::fail_failed, "... and failing");
  t.real("quality/warn_weak", "", openClosed(0, 1), &O::warn_weak,
         "Share of weak registrations that makes it degraded (at most fail_weak)");
  t.real("quality/fail_weak", "", openClosed(0, 1), &O::fail_weak, "... and failing");
  t.real("quality/warn_implausible", "", openClosed(0, 1), &O::warn_implausible,
         "Share of corrections beyond the odometry error model that makes it degraded (never "
         "failing: unambiguous scans are kept)");
  return t.take();
}

// --- relocalization: the global search of localization (relocalizer.h)
std::vector<Parameter<RelocalizationOptions>> buildRelocalization() {
  using O = RelocalizationOptions;
  TableBuilder<O> t;
  t.integer("relocalization/agreeing_scans", atLeast(1), &O::agreeing_scans,
            "Scans in a row that register where a global optimum moved by the odometry puts "
            "them before the robot is placed");
  t.real("relocalization/agreement_xy", "m", atLeast(0), &O::agreement_xy,
         "They agree within this plus the odometry's plausible drift");
  t.real("relocalization/agreement_theta", "rad", closedOpen(0, M_PI), &O::agreement_theta,
         "... and within this heading plus its drift");
  t.integer("relocalization/pyramid_levels", closed(1, 12), &O::pyramid_levels,
            "Branch and bound: pyramid levels above the grid");
  t.integer("relocalization/max_bounds", atLeast(1), &O::max_bounds,
            "Most region bounds one global search computes before it gives up (lost)");
  t.integer("relocalization/bounds_per_scan", atLeast(0), &O::bounds_per_scan,
            "Most region bounds a global search computes per scan (0: no limit); it goes on "
            "with the next scans, its optimum moved by the odometry since (without odometry "
            "it runs on its scan alone)");
  t.integer("relocalization/lost_bounds_per_scan", atLeast(0), &O::lost_bounds_per_scan,
            "... once a search found nothing like the scan in the map (no optimum, or one "
            "refused for other reasons than ambiguity): the robot searched for in the "
            "background, at about a tracked scan's CPU");
  t.integer("relocalization/max_points", atLeast(10), &O::max_points,
            "Scan points the global search uses (a uniform subsample)");
  t.integer("relocalization/search_every", atLeast(1), &O::search_every,
            "With no optimum to verify, the global search runs on every this-many-th scan");
  t.integer("relocalization/check_every", atLeast(0), &O::check_every,
            "While localized, a scan scoring below loop_closure/ambiguity_ratio times the "
            "tracking's usual score (averaged over about this many scans) is checked by the "
            "global search, at most once in this many scans; an accepted optimum elsewhere: "
            "relocalize (0: off)");
  t.integer("relocalization/place_candidates", atLeast(0), &O::place_candidates,
            "Prefilter: a global search opens only nodes near the this-many places of the map "
            "whose range profile best matches the scan's (0: the whole map at every heading)");
  t.integer("relocalization/place_headings", atLeast(1), &O::place_headings,
            "... at headings near each place's this-many best rotations of the profile");
  t.real("relocalization/place_spacing", "m", openClosed(0, 10), &O::place_spacing,
         "... the places: the map's free cells this far apart, searched within this of them");
  t.real("relocalization/place_range", "m", openClosed(0, 100), &O::place_range,
         "... their profiles' ranges clipped at this");
  return t.take();
}

// --- loop closure: submaps, loop detection, pose graph
std::vector<Parameter<LoopClosureOptions>> buildLoopClosure() {
  using O = LoopClosureOptions;
  TableBuilder<O> t;
  t.flag("loop_closure/enabled", &O::enabled,
         "Submaps, loop detection and pose-graph optimization (false: the incremental "
         "scan-to-map mapper alone)");
  t.real("loop_closure/submap_distance", "m", above(0), &O::submap_distance,
         "A new submap (graph node) after this much path");
  t.real("loop_closure/submap_angle", "rad", above(0), &O::submap_angle,
         "... or after this much turning");
  t.real("loop_closure/search_radius", "m", above(0), &O::search_radius,
         "Older submaps whose anchor is this close to a finished submap's are loop candidates");
  t.real("loop_closure/min_path_separation", "m", atLeast(0), &O::min_path_separation,
         "Candidates must lie this much path behind (not recent neighbours)");
  t.integer("loop_closure/max_candidates", atLeast(1), &O::max_candidates,
            "Nearest candidates tried per finished submap");
  t.integer("loop_closure/track_neighbours", atLeast(-1), &O::track_neighbours,
            "Candidates within this many submaps of the last accepted loop's target are only "
            "verified in the small window (-1: always search widely)");
  t.real("loop_closure/window_xy", "m", above(0), &O::window_xy,
         "Half-width of the wide loop search");
  t.real("loop_closure/window_theta", "rad", open(0, M_PI), &O::window_theta,
         "Angular half-width of the wide loop search");
  t.real("loop_closure/window_sigmas", "", atLeast(0), &O::window_sigmas,
         "The wide window grows to this many times the pose graph's uncertainty between the "
         "two submaps (sigma of the most certain chain of edges)");
  t.real("loop_closure/max_window_xy", "m", above(0), &O::max_window_xy,
         "Largest half-width of the wide loop search; a candidate whose window would be wider "
         "is not searched (a lookalike in the window could not be told from the place beyond)");
  t.real("loop_closure/max_window_theta", "rad", open(0, M_PI), &O::max_window_theta,
         "Largest angular half-width of the wide loop search");
  t.integer("loop_closure/max_pyramid_levels", atLeast(1), &O::max_pyramid_levels,
            "Most max-pooled levels above the grid for the coarse-to-fine loop search");
  t.real("loop_closure/coarse_cells_per_window", "", above(0), &O::coarse_cells_per_window,
         "The coarse level's cells are at most the window's half-width over this");
  t.integer("loop_closure/evaluations", atLeast(2), &O::evaluations,
            "Cuckoo search budget of the wide loop search on the coarse level (at least "
            "loop_closure/nests)");
  t.integer("loop_closure/nests", atLeast(2), &O::nests,
            "Cuckoo search population of the wide loop search");
  t.integer("loop_closure/refine_evaluations", atLeast(2), &O::refine_evaluations,
            "Cuckoo search budget per finer pyramid level and coarse optimum");
  t.integer("loop_closure/refined_optima", atLeast(1), &O::refined_optima,
            "Coarse optima refined down the pyramid");
  t.integer("loop_closure/early_evaluations", atLeast(0), &O::early_evaluations,
            "A wide loop search whose coarse bound is below loop_closure/early_min_bound after "
            "this many evaluations is refused there (0: never)");
  t.real("loop_closure/early_min_bound", "", closed(0, 1), &O::early_min_bound,
         "Coarse bound (of overlap x score) a wide loop search must reach within "
         "loop_closure/early_evaluations");
  t.real("loop_closure/smoothing_sigma_cells", "cells", atLeast(0), &O::smoothing_sigma_cells,
         "Reference smoothing for the wide loop search (0: none)");
  t.integer("loop_closure/max_points", atLeast(10), &O::max_points,
            "Submap points matched in a loop search");
  t.real("loop_closure/min_score", "", openClosed(0, 1), &O::min_score,
         "Loop accepted only with this normalized overlap");
  t.real("loop_closure/min_overlap", "", closed(0, 1), &O::min_overlap,
         "Fraction of points on known cells of the older submap needed");
  t.real("loop_closure/weak_min_score", "", openClosed(0, 1), &O::weak_min_score,
         "A loop scoring from this up to min_score waits for another loop to agree with it "
         "(none when not below min_score)");
  t.real("loop_closure/hold_correction", "", atLeast(0), &O::hold_correction,
         "A loop whose correction exceeds this fraction of its search window's half-width "
         "waits for another loop to agree with it (0: none)");
  t.flag("loop_closure/hold_beyond_window", &O::hold_beyond_window,
         "A candidate whose uncertainty exceeds the largest window is searched in it and waits "
         "for another loop to agree, instead of refused");
  t.real("loop_closure/consistency_chi2", "", above(0), &O::consistency_chi2,
         "Two loops agree when their cycle with the graph's chains closes within this chi^2");
  t.integer("loop_closure/consistency_submaps", atLeast(0), &O::consistency_submaps,
            "A waiting loop is dropped this many submaps after its own");
  t.real("loop_closure/ambiguity_distance", "m", above(0), &O::ambiguity_distance,
         "Optima this far from the best count as a second optimum");
  t.real("loop_closure/ambiguity_angle", "rad", above(0), &O::ambiguity_angle,
         "... or this far in angle");
  t.real("loop_closure/ambiguity_ratio", "", openClosed(0, 1), &O::ambiguity_ratio,
         "Rejected when the second optimum scores at least this fraction of the best");
  t.real("loop_closure/sequential_sigma_xy", "m", above(0), &O::sequential_sigma_xy,
         "Sequential edge: position sigma");
  t.real("loop_closure/sequential_sigma_xy_per_m", "", atLeast(0), &O::sequential_sigma_xy_per_m,
         "... plus this per metre");
  t.real("loop_closure/sequential_sigma_theta", "rad", above(0), &O::sequential_sigma_theta,
         "Sequential edge: heading sigma");
  t.real("loop_closure/sequential_sigma_theta_per_m", "rad/m", atLeast(0),
         &O::sequential_sigma_theta_per_m, "... plus this per metre");
  t.real("loop_closure/sequential_registration_weight", "", atLeast(0),
         &O::sequential_registration_weight,
         "Sequential edge: ... plus this times the registrations' covariances over the submap "
         "(0: none)");
  t.choice(
      "loop_closure/sequential_registration_accumulation", {"sum", "mean", "last"},
      [](const O& o) {
        switch (o.sequential_registration_accumulation) {
          case RegistrationAccumulation::Sum:
            return std::string("sum");
          case RegistrationAccumulation::Mean:
            return std::string("mean");
          default:
            return std::string("last");
        }
      },
      [](O& o, const std::string& v) {
        o.sequential_registration_accumulation = v == "sum"    ? RegistrationAccumulation::Sum
                                                 : v == "mean" ? RegistrationAccumulation::Mean
                                                               : RegistrationAccumulation::Last;
      },
      "How they make the edge's: their sum, their mean, or the anchor scan's");
  t.flag("loop_closure/sequential_registration_window", &O::sequential_registration_window,
         "The loop windows and the consistency check see the registrations' part too");
  t.real("loop_closure/loop_sigma_xy_min", "m", above(0), &O::loop_sigma_xy_min,
         "Loop edge: position sigma floor");
  t.real("loop_closure/loop_sigma_theta_min", "rad", above(0), &O::loop_sigma_theta_min,
         "Loop edge: heading sigma floor");
  t.real(
      "loop_closure/robust_kernel_width", "", atLeast(0),
      [](O& o) -> double& { return o.graph.robust_kernel_width; },
      "Cauchy kernel width (Mahalanobis distance) of the graph optimization (0: none)");
  t.integer(
      "loop_closure/robust_rounds", atLeast(1), [](O& o) -> int& { return o.graph.robust_rounds; },
      "Reweighting rounds of the robust optimization");
  t.integer(
      "loop_closure/max_iterations", atLeast(1),
      [](O& o) -> int& { return o.graph.max_iterations; },
      "Levenberg-Marquardt iterations per round");
  t.real("loop_closure/max_loop_chi2", "", atLeast(0), &O::max_loop_chi2,
         "A new loop edge whose chi^2 stays above this after the optimization is refused "
         "and the graph optimized without it (0: no check)");
  t.real("loop_closure/rebuild_shift", "m", atLeast(0), &O::rebuild_shift,
         "Rebuild the global map from the submaps when one moved this much");
  t.real("loop_closure/rebuild_radius", "m", atLeast(0), &O::rebuild_radius,
         "Lever arm that turns a submap's rotation into a shift for rebuild_shift");
  t.real("loop_closure/redraw_shift", "m", atLeast(0), &O::redraw_shift,
         "A rebuild draws again only the submaps whose scans moved more than this");
  t.real("loop_closure/layer_coverage", "", openClosed(0, 1), &O::layer_coverage,
         "A closed submap keeps no matching layer when this fraction of what it saw is "
         "covered by older submaps' layers (1: every submap keeps one)");
  return t.take();
}

// --- the ternary OccupancyGrid (/map, save_map, map.pgm): p = hits / (hits + passes)
std::vector<Parameter<OccupancyRule>> buildOccupancy() {
  using O = OccupancyRule;
  TableBuilder<O> t;
  t.real("occupancy/occupied_thresh", "", closedOpen(0, 1), &O::occupied_thresh,
         "A cell is occupied where its hit rate p exceeds this (and min_hits)");
  t.real("occupancy/free_thresh", "", closedOpen(0, 1), &O::free_thresh,
         "... free where p is below this (and min_readings); else unknown");
  t.integer("occupancy/min_hits", closed(1, 255), &O::min_hits,
            "Readings that must end in a cell before it is occupied");
  t.integer("occupancy/min_readings", closed(1, 255), &O::min_readings,
            "Readings (hits + passes) a cell needs before it is free");
  return t.take();
}

// Every table, built once.
struct Tables {
  std::vector<Parameter<SensorProfile>> sensor = buildSensor();
  std::vector<Parameter<LocalMapOptions>> local_map = buildLocalMap();
  std::vector<Parameter<RegistrationOptions>> registration = buildRegistration();
  std::vector<Parameter<CuckooOptions>> cuckoo = buildCuckoo();
  std::vector<Parameter<LoopClosureOptions>> loop_closure = buildLoopClosure();
  std::vector<Parameter<OccupancyRule>> occupancy = buildOccupancy();
  std::vector<Parameter<OdometryErrorModel>> odometry_error = buildOdometryError();
  std::vector<Parameter<QualityOptions>> quality = buildQuality();
  std::vector<Parameter<RelocalizationOptions>> relocalization = buildRelocalization();
  std::vector<MapperParameter> all = buildAll();

  std::vector<MapperParameter> buildAll() const {
    std::vector<MapperParameter> out;
    appendAs(out, sensor, &MapperOptions::sensor);
    appendAs(out, local_map, &MapperOptions::local_map);
    appendAs(out, registration, &MapperOptions::registration);
    appendAs(out, cuckoo, [](MapperOptions& o) -> CuckooOptions& { return o.registration.cuckoo; });
    for (auto& p : buildMapperGroup()) out.push_back(std::move(p));
    appendAs(out, odometry_error, &MapperOptions::odometry_error);
    appendAs(out, quality, &MapperOptions::quality);
    appendAs(out, loop_closure, &MapperOptions::loop_closure);
    appendAs(out, relocalization, &MapperOptions::relocalization);
    appendAs(out, occupancy, &MapperOptions::occupancy);
    return out;
  }
};

const Tables& tables() {
  static const Tables t;
  return t;
}

}  // namespace

const std::vector<Parameter<SensorProfile>>& sensorParameters() {
  return tables().sensor;
}
const std::vector<Parameter<LocalMapOptions>>& localMapParameters() {
  return tables().local_map;
}
const std::vector<Parameter<RegistrationOptions>>& registrationParameters() {
  return tables().registration;
}
const std::vector<Parameter<CuckooOptions>>& cuckooParameters() {
  return tables().cuckoo;
}
const std::vector<Parameter<LoopClosureOptions>>& loopClosureParameters() {
  return tables().loop_closure;
}
const std::vector<Parameter<OccupancyRule>>& occupancyParameters() {
  return tables().occupancy;
}
const std::vector<Parameter<OdometryErrorModel>>& odometryErrorParameters() {
  return tables().odometry_error;
}
const std::vector<Parameter<QualityOptions>>& qualityParameters() {
  return tables().quality;
}
const std::vector<Parameter<RelocalizationOptions>>& relocalizationParameters() {
  return tables().relocalization;
}
const std::vector<MapperParameter>& mapperParameters() {
  return tables().all;
}

const MapperParameter* findMapperParameter(const std::string& name) {
  for (const auto& p : mapperParameters())
    if (p.name == name) return &p;
  return nullptr;
}

}  // namespace fuzzy_slam
