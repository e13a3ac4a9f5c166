#include "fuzzy_slam/confidence_model.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "fuzzy_slam/parameter_table.h"

namespace fuzzy_slam {

namespace {
constexpr double kDeg = M_PI / 180.0;
}

SensorProfile sensorProfile(const std::string& name) {
  SensorProfile p;  // defaults are the URG-04LX of the paper
  if (name == kAutoSensorProfile) {
    p.name = name;  // the drivers pick the profile; until then the defaults above
    return p;
  }
  if (name == "urg04lx" || name == "custom") {
    p.name = name;
    // Angular step 360/1024 deg (the paper rounds it to 0.36 deg).
    p.delta_theta = 360.0 / 1024.0 * kDeg;
    return p;
  }
  if (name == "utm30lx") {
    // Hokuyo UTM-30LX datasheet: 0.1-10 m +-30 mm, 10-30 m +-50 mm;
    // 0.25 deg steps; range 0.1-30 m (the device reports up to ~60 m).
    p.name = name;
    p.delta_r_abs = 0.030;
    p.delta_r_rel = 0.005;  // 50 mm at 10 m, reached where the datasheet steps up
    p.delta_r_switch = 10.0;
    p.delta_theta = 0.25 * kDeg;
    p.range_min = 0.1;
    p.range_max = 30.0;
    p.k_poly.clear();
    p.k_table_range = {0.1, 10.0, 10.001, 30.0};
    p.k_table_value = {0.90, 0.80, 0.70, 0.55};
    return p;
  }
  if (name == "sick_lms") {
    // SICK LMS 200/291 technical description: systematic error +-15 mm
    // (mm mode; +-4 cm in cm mode), statistical 1 sigma 5 mm up to 8 m,
    // range to 80 m (81.9 m = no return), 1 deg steps in the logs here.
    p.name = name;
    p.delta_r_abs = 0.04;
    p.delta_r_rel = 0.005;
    p.delta_r_switch = 0.0;  // max(4 cm, 0.5 % of rho)
    p.delta_theta = 0.0;     // auto: the scan's step (1 deg in the CARMEN logs here)
    p.range_min = 0.1;
    p.range_max = 80.0;
    p.k_poly.clear();
    p.k_table_range = {0.1, 8.0, 20.0, 40.0, 80.0};
    p.k_table_value = {0.90, 0.85, 0.65, 0.45, 0.30};
    return p;
  }
  throw std::invalid_argument("unknown sensor profile '" + name +
                              "' (known: auto, urg04lx, utm30lx, sick_lms, custom)");
}

std::vector<std::string> sensorProfileNames() {
  return {kAutoSensorProfile, "urg04lx", "utm30lx", "sick_lms", "custom"};
}

void validate(const SensorProfile& p) {
  checkRanges(sensorParameters(), p);
  if (!(p.range_max > p.range_min))
    throwParameterError("sensor/range_max", parameterNumber(p.range_max) +
                                                " m must exceed sensor/range_min (" +
                                                parameterNumber(p.range_min) + " m)");
  if (p.k_table_range.size() != p.k_table_value.size())
    throwParameterError("sensor/k_table_value", std::to_string(p.k_table_value.size()) +
                                                    " values for the " +
                                                    std::to_string(p.k_table_range.size()) +
                                                    " ranges of sensor/k_table_range");
  if (p.k_table_range.empty() && p.k_poly.empty())
    throwParameterError("sensor/k_poly", "empty, and so is sensor/k_table_range: K(rho) needs one");
  for (size_t i = 1; i < p.k_table_range.size(); ++i)
    if (!(p.k_table_range[i] > p.k_table_range[i - 1]))
      throwParameterError("sensor/k_table_range",
                          "element " + std::to_string(i) + " does not exceed element " +
                              std::to_string(i - 1) + ": the ranges must increase");
}

void applyRatedRange(Scan& scan, const SensorProfile& p) {
  scan.range_min = std::max(scan.range_min, p.range_min);
  scan.range_max = scan.range_max > 0 ? std::min(scan.range_max, p.range_max) : p.range_max;
}

ConfidenceModel::ConfidenceModel(SensorProfile profile) : profile_(std::move(profile)) {
  validate(profile_);
}

double ConfidenceModel::deltaR(double rho) const {
  const auto& p = profile_;
  if (p.delta_r_switch > 0) return rho < p.delta_r_switch ? p.delta_r_abs : p.delta_r_rel * rho;
  return std::max(p.delta_r_abs, p.delta_r_rel * rho);
}

double ConfidenceModel::kRaw(double rho) const {
  const auto& p = profile_;
  if (!p.k_table_range.empty()) {
    const auto& xs = p.k_table_range;
    const auto& ys = p.k_table_value;
    if (rho <= xs.front()) return ys.front();
    if (rho >= xs.back()) return ys.back();
    const size_t i = std::upper_bound(xs.begin(), xs.end(), rho) - xs.begin();
    const double t = (rho - xs[i - 1]) / (xs[i] - xs[i - 1]);
    return ys[i - 1] + t * (ys[i] - ys[i - 1]);
  }
  // Eq. (4): rho in the polynomial's unit (millimetres for the paper's fit).
  const double r = rho / p.k_poly_unit;
  double k = 0.0;
  for (size_t i = p.k_poly.size(); i-- > 0;) k = k * r + p.k_poly[i];
  return k;
}

double ConfidenceModel::kOfRange(double rho) const {
  // Eq. (4) falls below zero beyond ~3.65 m and is only fitted on 20-4095 mm:
  // a confidence must stay in [0, 1].
  return std::clamp(kRaw(rho), 0.0, 1.0);
}

double ConfidenceModel::obstacle(double rho, double phi, double r, double theta,
                                 double scan_step) const {
  const double fr = radialObstacleFactor(r - rho, deltaR(rho));
  if (fr <= 0) return 0.0;
  const double ft = angularFactor(normalizeAngleDiff(theta - phi), deltaTheta(scan_step));
  return kOfRange(rho) * fr * ft;
}

double ConfidenceModel::space(double rho, double phi, double r, double theta,
                              double scan_step) const {
  const double ft = angularFactor(normalizeAngleDiff(theta - phi), deltaTheta(scan_step));
  if (ft <= 0 || r < 0 || r > rho) return 0.0;
  const double dr = deltaR(rho);
  if (r < rho - dr) return ft;
  const double u = (r - rho) / dr;
  return u * u * ft;
}

}  // namespace fuzzy_slam
