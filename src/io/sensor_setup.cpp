#include "fuzzy_slam/io/sensor_setup.h"

#include <algorithm>
#include <cstdio>

#include "fuzzy_slam/io/mapper_params.h"

namespace fuzzy_slam {
namespace io {

namespace {
bool given(const std::vector<std::pair<std::string, std::string>>& params,
           const std::string& name) {
  for (const auto& p : params)
    if (p.first == name) return true;
  return false;
}
}  // namespace

SensorSetup setUpSensor(const std::vector<Scan>& probe,
                        const std::vector<std::pair<std::string, std::string>>& params) {
  SensorSetup s;
  applyParams(s.options, params);
  s.profile_given = s.options.sensor.name != kAutoSensorProfile;
  if (s.profile_given) {
    s.profile_reason = "given";
  } else if (!probe.empty()) {
    const SensorIdentification id = identifySensor(probe.front());
    s.profile_reason = "picked from the scans: " + id.reason;
    // The profile first, then every other parameter as given (their sensor/*
    // fields override the profile's).
    std::vector<std::pair<std::string, std::string>> chosen = {{"sensor/profile", id.profile}};
    for (const auto& p : params)
      if (p.first != "sensor/profile") chosen.push_back(p);
    s.options = MapperOptions();
    applyParams(s.options, chosen);
  } else {
    s.profile_reason = "no scans to pick it from: the urg04lx values";
  }
  s.range_max_given = given(params, "sensor/range_max");
  if (s.range_max_given)
    s.no_return.reason = "not looked for: sensor/range_max is given";
  else
    s.no_return = findNoReturnPeak(probe);
  for (const Scan& scan : probe)
    countRangeFit(scan, s.options.sensor.range_max, s.no_return, s.probe_fit);
  return s;
}

std::string SensorSetup::profileText() const {
  return "sensor profile " + options.sensor.name + " (" + profile_reason + ")";
}

std::string SensorSetup::noReturnText() const {
  if (!no_return.found) return "no no-return value (" + no_return.reason + ")";
  char what[120];
  std::snprintf(what, sizeof(what), "readings in [%.2f, %.2f] m are no-returns (", no_return.low,
                no_return.high);
  return what + no_return.reason + ")";
}

std::string SensorSetup::fitWarning(const RangeFit& fit) const {
  if (!fit.poor()) return "";
  char what[240];
  std::snprintf(what, sizeof(what),
                "sensor profile %s drops %zu of %zu valid readings (%.0f %%) at or beyond its "
                "range_max %.4g m: wrong profile? (set sensor/profile, or sensor/range_max)",
                options.sensor.name.c_str(), fit.beyond, fit.valid, 100.0 * fit.share(),
                options.sensor.range_max);
  return what;
}

SensorInputFilter SensorSetup::filter() const {
  return SensorInputFilter(no_return, options.sensor.range_max);
}

SensorProbe readSensorProbe(LogReader& reader, size_t max_records) {
  size_t limit = 10 * kSensorProbeScans;
  if (max_records > 0) limit = std::min(limit, max_records);
  SensorProbe p;
  LogRecord r;
  while (p.scans.size() < kSensorProbeScans && p.head.size() < limit && reader.next(r)) {
    p.head.push_back(r);
    if (r.rejected.empty()) p.scans.push_back(r.scan);
  }
  return p;
}

}  // namespace io
}  // namespace fuzzy_slam
