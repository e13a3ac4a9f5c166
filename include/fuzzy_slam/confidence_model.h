// The fuzzy confidence model of one range reading: equations (1)-(4) of the
// paper. Units are metres and radians; only K(rho) of eq. (4) is evaluated in
// millimetres, inside kOfRange().
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "fuzzy_slam/pose2d.h"
#include "fuzzy_slam/scan.h"

namespace fuzzy_slam {

// What a sensor's accuracy looks like to the model. Profiles are picked by
// name (sensorProfile()) and any field can be overridden by parameters.
struct SensorProfile {
  std::string name = "urg04lx";
  // delta_r(rho) = delta_r_abs                 for rho <  delta_r_switch
  //              = delta_r_rel * rho           for rho >= delta_r_switch
  // (the URG-04LX datasheet form: +-10 mm below 1 m, +-1 % beyond). Where the
  // two parts are meant to add instead, set delta_r_switch = 0 and the result
  // is max(delta_r_abs, delta_r_rel * rho).
  double delta_r_abs = 0.010;   // m
  double delta_r_rel = 0.01;    // fraction of rho
  double delta_r_switch = 1.0;  // m
  // rad, half-width of the angular support (eq. 2); 0 = the scan's own
  // angular step (for sensors run at several resolutions, like the SICK LMS).
  double delta_theta = 0.006136;
  double range_min = 0.020;  // m
  double range_max = 4.095;  // m
  // K(rho): a polynomial in rho expressed in `k_poly_unit` metres (1e-3 =
  // millimetres as in eq. 4), coefficients from the constant term up; or, when
  // k_table_range is not empty, a piecewise-linear table (metres -> K). The
  // result is clamped to [0, 1] (eq. 4 goes negative beyond ~3.65 m).
  std::vector<double> k_poly = {0.76, -1.12e-4, 4.56e-7, -5.96e-10, 2.82e-13, -5.96e-17, 4.70e-21};
  double k_poly_unit = 1e-3;
  std::vector<double> k_table_range;
  std::vector<double> k_table_value;
  // Below this K a reading is too uncertain to count as an obstacle at all.
  double k_floor = 0.0;
};

// Known profiles: "urg04lx", "utm30lx", "sick_lms", "custom" (= urg04lx values
// as a starting point for overrides), and "auto": chosen by the drivers from
// the first scans (io/sensor_setup.h); until then, and for a Mapper used
// directly, the defaults of SensorProfile (the paper's URG-04LX). Throws
// std::invalid_argument otherwise.
constexpr const char* kAutoSensorProfile = "auto";
SensorProfile sensorProfile(const std::string& name);
std::vector<std::string> sensorProfileNames();
// Throws std::invalid_argument naming the bad sensor/* parameter.
void validate(const SensorProfile& p);

// The profile's rated range limits the scan's own: below range_min a reading
// is ignored, at or beyond range_max it is a no-return. K(rho) is only known
// inside the rated range (eq. 4 is fitted on 20-4095 mm and rises again
// beyond 4.7 m: a URG-04LX reporting 5.4 m must not count as a confident
// obstacle).
void applyRatedRange(Scan& scan, const SensorProfile& p);

class ConfidenceModel {
 public:
  explicit ConfidenceModel(SensorProfile profile = SensorProfile());

  const SensorProfile& profile() const { return profile_; }

  double deltaR(double rho) const;
  // delta_theta for a scan with angular step `scan_step` (used when the
  // profile's delta_theta is 0 = auto).
  double deltaTheta(double scan_step) const {
    return profile_.delta_theta > 0 ? profile_.delta_theta : std::abs(scan_step);
  }
  double deltaTheta() const { return profile_.delta_theta; }
  // K_{r,theta}(rho) of eq. (4) (or the profile's table), clamped to [0, 1].
  double kOfRange(double rho) const;
  // Unclamped K, for documentation and tests of the clamp.
  double kRaw(double rho) const;

  // Eq. (2): obstacle confidence at (r, theta) of the reading (rho, phi) of
  // a scan with angular step `scan_step` (matters only for delta_theta auto).
  double obstacle(double rho, double phi, double r, double theta, double scan_step = 0) const;
  // Eq. (3): free-space confidence at (r, theta) of the reading (rho, phi).
  double space(double rho, double phi, double r, double theta, double scan_step = 0) const;

  // The two factors, for code that evaluates them separately (fast paths).
  static double radialObstacleFactor(double dr, double delta_r) {
    const double u = dr / delta_r;
    return (u >= -1.0 && u <= 1.0) ? 1.0 - u * u : 0.0;
  }
  static double angularFactor(double dtheta, double delta_theta) {
    if (!(delta_theta > 0)) return dtheta == 0 ? 1.0 : 0.0;
    const double v = dtheta / delta_theta;
    return (v >= -1.0 && v <= 1.0) ? 1.0 - v * v : 0.0;
  }

 private:
  SensorProfile profile_;
};

}  // namespace fuzzy_slam
