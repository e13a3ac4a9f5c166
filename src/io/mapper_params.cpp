#include "fuzzy_slam/io/mapper_params.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "text_tokens.h"

namespace fuzzy_slam {
namespace io {

namespace {

[[noreturn]] void bad(const std::string& name, const std::string& why) {
  throw std::invalid_argument("parameter '" + name + "': " + why);
}

double toDouble(const std::string& name, const std::string& v) {
  double d;
  if (!parseNumber(v, d)) bad(name, "'" + v + "' is not a finite number");
  return d;
}

long long toInteger(const std::string& name, const std::string& v, long long lo, long long hi) {
  char* end = nullptr;
  errno = 0;
  const long long i = std::strtoll(v.c_str(), &end, 10);
  if (v.empty() || errno != 0 || end != v.c_str() + v.size())
    bad(name, "'" + v + "' is not an integer");
  if (i < lo || i > hi)
    bad(name, std::to_string(i) + " is out of range [" + std::to_string(lo) + ", " +
                  std::to_string(hi) + "]");
  return i;
}

std::vector<double> toList(const std::string& name, const std::string& v) {
  std::string s = v;
  for (char& c : s)
    if (c == ',' || c == '[' || c == ']') c = ' ';
  std::vector<double> out;
  for (const auto& t : splitWhitespace(s)) out.push_back(toDouble(name, t));
  return out;
}

std::string fmt(double v) {
  std::ostringstream o;
  o.precision(6);
  o << v;
  return o.str();
}

std::string fmtList(const std::vector<double>& v) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? "," : "") + fmt(v[i]);
  return s;
}

template <typename T>
using Ref = T& (*)(MapperOptions&);

template <typename T>
T& field(Ref<T> ref, const MapperOptions& o) {
  return ref(const_cast<MapperOptions&>(o));
}

MapperParam real(std::string name, std::string unit, std::string desc, Ref<double> ref) {
  const std::string n = name;
  return {std::move(name), std::move(unit), std::move(desc),
          [n, ref](MapperOptions& o, const std::string& v) { ref(o) = toDouble(n, v); },
          [ref](const MapperOptions& o) { return fmt(field(ref, o)); }};
}

template <typename T>
MapperParam integer(std::string name, std::string unit, std::string desc, Ref<T> ref, long long lo,
                    long long hi) {
  const std::string n = name;
  return {std::move(name), std::move(unit), std::move(desc),
          [n, ref, lo, hi](MapperOptions& o, const std::string& v) {
            ref(o) = static_cast<T>(toInteger(n, v, lo, hi));
          },
          [ref](const MapperOptions& o) { return std::to_string(field(ref, o)); }};
}

MapperParam list(std::string name, std::string unit, std::string desc,
                 Ref<std::vector<double>> ref) {
  const std::string n = name;
  return {std::move(name), std::move(unit), std::move(desc),
          [n, ref](MapperOptions& o, const std::string& v) { ref(o) = toList(n, v); },
          [ref](const MapperOptions& o) { return fmtList(field(ref, o)); }};
}

MapperParam boolean(std::string name, std::string desc, Ref<bool> ref) {
  const std::string n = name;
  return {std::move(name), "", std::move(desc),
          [n, ref](MapperOptions& o, const std::string& v) {
            if (v == "true" || v == "1")
              ref(o) = true;
            else if (v == "false" || v == "0")
              ref(o) = false;
            else
              bad(n, "'" + v + "' is not a boolean (true, false, 1, 0)");
          },
          [ref](const MapperOptions& o) { return std::string(field(ref, o) ? "true" : "false"); }};
}

constexpr long long kIntMax = std::numeric_limits<int>::max();

std::vector<MapperParam> buildTable() {
  std::vector<MapperParam> t;
  // --- sensor model (eqs. 1-4)
  t.push_back({"sensor/profile", "",
               "Sensor profile (auto, urg04lx, utm30lx, sick_lms, custom); auto: from the first "
               "scans' angular step, field of view and range_max; sets every sensor/* field, "
               "applied before the other sensor/* parameters",
               [](MapperOptions& o, const std::string& v) {
                 try {
                   o.sensor = sensorProfile(v);
                 } catch (const std::invalid_argument& e) {
                   bad("sensor/profile", e.what());
                 }
               },
               [](const MapperOptions& o) { return o.sensor.name; }});
  t.push_back(real("sensor/delta_r_abs", "m", "Range accuracy below delta_r_switch (eq. 1)",
                   [](MapperOptions& o) -> double& { return o.sensor.delta_r_abs; }));
  t.push_back(real("sensor/delta_r_rel", "",
                   "Range accuracy as a fraction of the range beyond delta_r_switch",
                   [](MapperOptions& o) -> double& { return o.sensor.delta_r_rel; }));
  t.push_back(real("sensor/delta_r_switch", "m",
                   "Range where the relative accuracy takes over (0: max of both)",
                   [](MapperOptions& o) -> double& { return o.sensor.delta_r_switch; }));
  t.push_back(real("sensor/delta_theta", "rad", "Half-width of a reading's angular support (eq. 2)",
                   [](MapperOptions& o) -> double& { return o.sensor.delta_theta; }));
  t.push_back(real("sensor/range_min", "m", "Readings below are ignored",
                   [](MapperOptions& o) -> double& { return o.sensor.range_min; }));
  t.push_back(real("sensor/range_max", "m",
                   "Readings at or beyond are no-return (max range); unless given, a no-return "
                   "value found in the first scans counts as no-return too",
                   [](MapperOptions& o) -> double& { return o.sensor.range_max; }));
  t.push_back(list("sensor/k_poly", "",
                   "K(rho) polynomial coefficients, constant term first (eq. 4)",
                   [](MapperOptions& o) -> std::vector<double>& { return o.sensor.k_poly; }));
  t.push_back(real("sensor/k_poly_unit", "m",
                   "Unit of rho in k_poly (1e-3: millimetres as in eq. 4)",
                   [](MapperOptions& o) -> double& { return o.sensor.k_poly_unit; }));
  t.push_back(
      list("sensor/k_table_range", "m", "K(rho) table ranges (overrides k_poly when set)",
           [](MapperOptions& o) -> std::vector<double>& { return o.sensor.k_table_range; }));
  t.push_back(
      list("sensor/k_table_value", "", "K(rho) table values, one per k_table_range entry",
           [](MapperOptions& o) -> std::vector<double>& { return o.sensor.k_table_value; }));
  t.push_back(real("sensor/k_floor", "", "Readings with K below this make no obstacle",
                   [](MapperOptions& o) -> double& { return o.sensor.k_floor; }));
  // --- local maps (eqs. 5-6)
  t.push_back(real("local_map/resolution", "m", "Cell size of the local and global maps",
                   [](MapperOptions& o) -> double& { return o.local_map.resolution; }));
  t.push_back(
      real("local_map/max_range_clear_distance", "m",
           "No-return readings clear free space up to this distance (0: not at all)",
           [](MapperOptions& o) -> double& { return o.local_map.max_range_clear_distance; }));
  t.push_back(real("local_map/space_max_range", "m",
                   "Free space is drawn up to this range (0: no limit)",
                   [](MapperOptions& o) -> double& { return o.local_map.space_max_range; }));
  // --- registration (eqs. 8-9 + Cuckoo search)
  t.push_back(real("registration/window_xy", "m",
                   "Half-width of the search box around the prediction",
                   [](MapperOptions& o) -> double& { return o.registration.window_xy; }));
  t.push_back(real("registration/window_theta", "rad", "Angular half-width of the search box",
                   [](MapperOptions& o) -> double& { return o.registration.window_theta; }));
  t.push_back(
      real("registration/smoothing_sigma_cells", "cells",
           "Gaussian smoothing of the reference layer for the search (0: none)",
           [](MapperOptions& o) -> double& { return o.registration.smoothing_sigma_cells; }));
  t.push_back(integer<int>(
      "registration/refine_evaluations", "",
      "Local refinement budget on the unsmoothed layer (0: off)",
      [](MapperOptions& o) -> int& { return o.registration.refine_evaluations; }, 0, kIntMax));
  t.push_back(integer<int>(
      "registration/hit_refine_iterations", "",
      "Gauss-Newton iterations of the final sub-cell refinement on the map's mean hits (0: off)",
      [](MapperOptions& o) -> int& { return o.registration.hit_refine_iterations; }, 0, kIntMax));
  t.push_back(real("registration/hit_match_distance", "m",
                   "A registration point pairs with a mean hit this close in the refinement",
                   [](MapperOptions& o) -> double& { return o.registration.hit_match_distance; }));
  t.push_back(integer<int>(
      "registration/max_points", "", "Registration points kept (uniform subsample)",
      [](MapperOptions& o) -> int& { return o.registration.max_points; }, 1, kIntMax));
  t.push_back(real("registration/min_overlap", "",
                   "Fraction of points on known reference cells needed to register",
                   [](MapperOptions& o) -> double& { return o.registration.min_overlap; }));
  t.push_back(real("registration/crop_tolerance", "m",
                   "A point takes part when a seen reference cell lies this close to where the "
                   "prediction puts it (eq. 8; 0: its own cell)",
                   [](MapperOptions& o) -> double& { return o.registration.crop_tolerance; }));
  t.push_back(boolean("registration/confidence_weights",
                      "Weight registration points by their confidence K(rho) (false: all alike)",
                      [](MapperOptions& o) -> bool& { return o.registration.confidence_weights; }));
  t.push_back(real("registration/min_score", "",
                   "Normalized fuzzy overlap below which registration fails",
                   [](MapperOptions& o) -> double& { return o.registration.min_score; }));
  t.push_back(real("registration/margin", "m", "Added around the predicted footprint when cropping",
                   [](MapperOptions& o) -> double& { return o.registration.margin; }));
  t.push_back(
      real("registration/prior_weight", "",
           "Quadratic pull toward the prediction, in score units at the window edge (0: off)",
           [](MapperOptions& o) -> double& { return o.registration.prior_weight; }));
  t.push_back(integer<int>(
      "cuckoo/nests", "", "Cuckoo search population",
      [](MapperOptions& o) -> int& { return o.registration.cuckoo.nests; }, 2, kIntMax));
  t.push_back(
      real("cuckoo/discovery_rate", "", "pa: fraction of nests abandoned per generation",
           [](MapperOptions& o) -> double& { return o.registration.cuckoo.discovery_rate; }));
  t.push_back(real("cuckoo/step_scale", "", "Levy step scale alpha, relative to the box size",
                   [](MapperOptions& o) -> double& { return o.registration.cuckoo.step_scale; }));
  t.push_back(real("cuckoo/levy_beta", "", "Levy exponent beta (Mantegna's algorithm)",
                   [](MapperOptions& o) -> double& { return o.registration.cuckoo.levy_beta; }));
  t.push_back(integer<int>(
      "cuckoo/max_evaluations", "", "Cost evaluations per scan",
      [](MapperOptions& o) -> int& { return o.registration.cuckoo.max_evaluations; }, 1, kIntMax));
  t.push_back(integer<int>(
      "cuckoo/stall_generations", "",
      "Stop after this many generations without improvement (0: off)",
      [](MapperOptions& o) -> int& { return o.registration.cuckoo.stall_generations; }, 0,
      kIntMax));
  t.push_back(
      real("cuckoo/stall_tolerance", "", "Improvement that counts against stalling",
           [](MapperOptions& o) -> double& { return o.registration.cuckoo.stall_tolerance; }));
  // --- mapper
  t.push_back({"mapper/motion_model", "",
               "Motion prediction: odometry, commanded_velocity, constant_velocity, none",
               [](MapperOptions& o, const std::string& v) {
                 try {
                   o.motion_model = motionModelFromString(v);
                 } catch (const std::invalid_argument& e) {
                   bad("mapper/motion_model", e.what());
                 }
               },
               [](const MapperOptions& o) { return toString(o.motion_model); }});
  t.push_back({"mapper/reference", "",
               "What scans register against: global_map (scan-to-map) or previous_scan",
               [](MapperOptions& o, const std::string& v) {
                 if (v == "global_map") {
                   o.reference = RegistrationReferenceKind::GlobalMap;
                 } else if (v == "previous_scan") {
                   o.reference = RegistrationReferenceKind::PreviousScan;
                 } else {
                   bad("mapper/reference", "'" + v + "' (known: global_map, previous_scan)");
                 }
               },
               [](const MapperOptions& o) {
                 return std::string(o.reference == RegistrationReferenceKind::GlobalMap
                                        ? "global_map"
                                        : "previous_scan");
               }});
  t.push_back(real("mapper/unknown_level", "", "u of eq. (7): the combined value of unseen cells",
                   [](MapperOptions& o) -> double& { return o.unknown_level; }));
  t.push_back(real("mapper/map_update_distance", "m",
                   "Integrate a scan after this much travel (0: every scan)",
                   [](MapperOptions& o) -> double& { return o.map_update_distance; }));
  t.push_back(real("mapper/map_update_angle", "rad",
                   "Integrate a scan after this much turning (0: every scan)",
                   [](MapperOptions& o) -> double& { return o.map_update_angle; }));
  t.push_back(real("mapper/map_update_range_fraction", "",
                   "... and at least this fraction of the median range of the last scan integrated "
                   "(0: off)",
                   [](MapperOptions& o) -> double& { return o.map_update_range_fraction; }));
  t.push_back(integer<uint64_t>(
      "mapper/seed", "", "Seed of every random choice",
      [](MapperOptions& o) -> uint64_t& { return o.seed; }, 0,
      std::numeric_limits<long long>::max()));
  t.push_back(real("mapper/unmeasured_window_xy", "m",
                   "Search half-width when the motion is not measured (motion model "
                   "constant_velocity, commanded_velocity or none)",
                   [](MapperOptions& o) -> double& { return o.unmeasured_window_xy; }));
  t.push_back(real("mapper/unmeasured_window_theta", "rad",
                   "Angular search half-width when the motion is not measured",
                   [](MapperOptions& o) -> double& { return o.unmeasured_window_theta; }));
  t.push_back(integer<size_t>(
      "mapper/min_valid_readings", "", "Scans with fewer valid readings are rejected",
      [](MapperOptions& o) -> size_t& { return o.min_valid_readings; }, 0, kIntMax));
  t.push_back(integer<size_t>(
      "mapper/max_consecutive_failures", "",
      "After this many failed registrations in a row the next scan is mapped at its predicted pose "
      "(0: never)",
      [](MapperOptions& o) -> size_t& { return o.max_consecutive_failures; }, 0, kIntMax));
  t.push_back(real("mapper/max_prediction_gap", "s",
                   "Velocity-based predictions extrapolate over at most this long",
                   [](MapperOptions& o) -> double& { return o.max_prediction_gap; }));
  t.push_back(
      boolean("mapper/deskew",
              "Fold the robot's turn during a sweep into the scan's beam angles (scans with "
              "a time increment)",
              [](MapperOptions& o) -> bool& { return o.deskew; }));
  // --- loop closure: submaps, loop detection, pose graph
  t.push_back(boolean("loop_closure/enabled",
                      "Submaps, loop detection and pose-graph optimization (false: the incremental "
                      "scan-to-map mapper alone)",
                      [](MapperOptions& o) -> bool& { return o.loop_closure.enabled; }));
  t.push_back(real("loop_closure/submap_distance", "m",
                   "A new submap (graph node) after this much path",
                   [](MapperOptions& o) -> double& { return o.loop_closure.submap_distance; }));
  t.push_back(real("loop_closure/submap_angle", "rad", "... or after this much turning",
                   [](MapperOptions& o) -> double& { return o.loop_closure.submap_angle; }));
  t.push_back(
      real("loop_closure/search_radius", "m",
           "Older submaps whose anchor is this close to a finished submap's are loop candidates",
           [](MapperOptions& o) -> double& { return o.loop_closure.search_radius; }));
  t.push_back(real("loop_closure/min_path_separation", "m",
                   "Candidates must lie this much path behind (not recent neighbours)",
                   [](MapperOptions& o) -> double& { return o.loop_closure.min_path_separation; }));
  t.push_back(integer<int>(
      "loop_closure/max_candidates", "", "Nearest candidates tried per finished submap",
      [](MapperOptions& o) -> int& { return o.loop_closure.max_candidates; }, 1, kIntMax));
  t.push_back(integer<int>(
      "loop_closure/track_neighbours", "",
      "Candidates within this many submaps of the last accepted loop's target are only "
      "verified in the small window (-1: always search widely)",
      [](MapperOptions& o) -> int& { return o.loop_closure.track_neighbours; }, -1, kIntMax));
  t.push_back(real("loop_closure/window_xy", "m", "Half-width of the wide loop search",
                   [](MapperOptions& o) -> double& { return o.loop_closure.window_xy; }));
  t.push_back(real("loop_closure/window_theta", "rad", "Angular half-width of the wide loop search",
                   [](MapperOptions& o) -> double& { return o.loop_closure.window_theta; }));
  t.push_back(integer<int>(
      "loop_closure/evaluations", "", "Cuckoo search budget of the wide loop search",
      [](MapperOptions& o) -> int& { return o.loop_closure.evaluations; }, 1, kIntMax));
  t.push_back(integer<int>(
      "loop_closure/nests", "", "Cuckoo search population of the wide loop search",
      [](MapperOptions& o) -> int& { return o.loop_closure.nests; }, 2, kIntMax));
  t.push_back(
      real("loop_closure/smoothing_sigma_cells", "cells",
           "Reference smoothing for the wide loop search (0: none)",
           [](MapperOptions& o) -> double& { return o.loop_closure.smoothing_sigma_cells; }));
  t.push_back(integer<int>(
      "loop_closure/max_points", "", "Submap points matched in a loop search",
      [](MapperOptions& o) -> int& { return o.loop_closure.max_points; }, 10, kIntMax));
  t.push_back(real("loop_closure/min_score", "", "Loop accepted only with this normalized overlap",
                   [](MapperOptions& o) -> double& { return o.loop_closure.min_score; }));
  t.push_back(real("loop_closure/min_overlap", "",
                   "Fraction of points on known cells of the older submap needed",
                   [](MapperOptions& o) -> double& { return o.loop_closure.min_overlap; }));
  t.push_back(real("loop_closure/ambiguity_distance", "m",
                   "Optima this far from the best count as a second optimum",
                   [](MapperOptions& o) -> double& { return o.loop_closure.ambiguity_distance; }));
  t.push_back(real("loop_closure/ambiguity_angle", "rad", "... or this far in angle",
                   [](MapperOptions& o) -> double& { return o.loop_closure.ambiguity_angle; }));
  t.push_back(real("loop_closure/ambiguity_ratio", "",
                   "Rejected when the second optimum scores at least this fraction of the best",
                   [](MapperOptions& o) -> double& { return o.loop_closure.ambiguity_ratio; }));
  t.push_back(real("loop_closure/sequential_sigma_xy", "m", "Sequential edge: position sigma",
                   [](MapperOptions& o) -> double& { return o.loop_closure.sequential_sigma_xy; }));
  t.push_back(
      real("loop_closure/sequential_sigma_xy_per_m", "", "... plus this per metre",
           [](MapperOptions& o) -> double& { return o.loop_closure.sequential_sigma_xy_per_m; }));
  t.push_back(
      real("loop_closure/sequential_sigma_theta", "rad", "Sequential edge: heading sigma",
           [](MapperOptions& o) -> double& { return o.loop_closure.sequential_sigma_theta; }));
  t.push_back(real(
      "loop_closure/sequential_sigma_theta_per_m", "rad", "... plus this per metre",
      [](MapperOptions& o) -> double& { return o.loop_closure.sequential_sigma_theta_per_m; }));
  t.push_back(real("loop_closure/loop_sigma_xy_min", "m", "Loop edge: position sigma floor",
                   [](MapperOptions& o) -> double& { return o.loop_closure.loop_sigma_xy_min; }));
  t.push_back(
      real("loop_closure/loop_sigma_theta_min", "rad", "Loop edge: heading sigma floor",
           [](MapperOptions& o) -> double& { return o.loop_closure.loop_sigma_theta_min; }));
  t.push_back(
      real("loop_closure/robust_kernel_width", "",
           "Cauchy kernel width (Mahalanobis distance) of the graph optimization (0: none)",
           [](MapperOptions& o) -> double& { return o.loop_closure.graph.robust_kernel_width; }));
  t.push_back(integer<int>(
      "loop_closure/robust_rounds", "", "Reweighting rounds of the robust optimization",
      [](MapperOptions& o) -> int& { return o.loop_closure.graph.robust_rounds; }, 1, kIntMax));
  t.push_back(integer<int>(
      "loop_closure/max_iterations", "", "Levenberg-Marquardt iterations per round",
      [](MapperOptions& o) -> int& { return o.loop_closure.graph.max_iterations; }, 1, kIntMax));
  t.push_back(real("loop_closure/max_loop_chi2", "",
                   "A new loop edge whose chi^2 stays above this after the optimization is refused "
                   "and the graph optimized without it (0: no check)",
                   [](MapperOptions& o) -> double& { return o.loop_closure.max_loop_chi2; }));
  t.push_back(real("loop_closure/rebuild_shift", "m",
                   "Rebuild the global map from the submaps when one moved this much",
                   [](MapperOptions& o) -> double& { return o.loop_closure.rebuild_shift; }));
  t.push_back(real("loop_closure/rebuild_radius", "m",
                   "Lever arm that turns a submap's rotation into a shift for rebuild_shift",
                   [](MapperOptions& o) -> double& { return o.loop_closure.rebuild_radius; }));
  return t;
}

}  // namespace

const std::vector<MapperParam>& mapperParams() {
  static const std::vector<MapperParam> table = buildTable();
  return table;
}

const MapperParam* findMapperParam(const std::string& name) {
  for (const auto& p : mapperParams())
    if (p.name == name) return &p;
  return nullptr;
}

void applyParam(MapperOptions& options, const std::string& name, const std::string& value) {
  const MapperParam* p = findMapperParam(name);
  if (!p) bad(name, "unknown parameter (fuzzy_slam_offline --list-params shows them all)");
  p->set(options, value);
}

void applyParams(MapperOptions& options,
                 const std::vector<std::pair<std::string, std::string>>& params) {
  for (const auto& [name, value] : params)
    if (name == "sensor/profile") applyParam(options, name, value);
  for (const auto& [name, value] : params)
    if (name != "sensor/profile") applyParam(options, name, value);
  validate(options);
}

std::pair<std::string, std::string> splitAssignment(const std::string& text) {
  const size_t eq = text.find('=');
  if (eq == std::string::npos || eq == 0)
    throw std::invalid_argument("'" + text + "': expected name=value");
  return {text.substr(0, eq), text.substr(eq + 1)};
}

std::string mapperParamsMarkdown(const MapperOptions& defaults) {
  std::ostringstream o;
  o << "| parameter | unit | default | description |\n|---|---|---|---|\n";
  for (const auto& p : mapperParams()) {
    std::string def = p.get(defaults);
    if (p.unit == "rad") def += " (" + fmt(std::stod(def) * 180.0 / M_PI) + " deg)";
    o << "| `" << p.name << "` | " << p.unit << " | " << def << " | " << p.description << " |\n";
  }
  return o.str();
}

}  // namespace io
}  // namespace fuzzy_slam
