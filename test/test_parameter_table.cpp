// The parameter table is the one contract of every mapper parameter: its
// ranges are what validate() accepts, and every refusal names the parameter
// (group/name), its range and unit.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "fuzzy_slam/cuckoo_search.h"
#include "fuzzy_slam/mapper.h"
#include "fuzzy_slam/parameter_table.h"

using namespace fuzzy_slam;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The message validate() throws for `o`, empty when it accepts.
std::string refusal(const MapperOptions& o) {
  try {
    validate(o);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

// validate() also relates pairs of parameters; move the partner out of the
// way of the value under test so that only the range is tested.
void satisfyPartner(const std::string& name, MapperOptions& o) {
  if (name == "sensor/range_min") o.sensor.range_max = o.sensor.range_min + 1.0;
  if (name == "sensor/range_max") o.sensor.range_min = 0.0;
  if (name == "sensor/k_table_range")
    o.sensor.k_table_value.assign(o.sensor.k_table_range.size(), 0.5);
  auto& c = o.registration.cuckoo;
  if (name == "cuckoo/nests") c.max_evaluations = std::max(c.max_evaluations, c.nests);
  if (name == "cuckoo/max_evaluations") c.nests = std::max(2, std::min(c.nests, c.max_evaluations));
  auto& l = o.loop_closure;
  if (name == "loop_closure/nests") l.evaluations = std::max(l.evaluations, l.nests);
  if (name == "loop_closure/evaluations") l.nests = std::max(2, std::min(l.nests, l.evaluations));
  // free_thresh <= occupied_thresh < 1: the partner at the end of its range.
  if (name == "occupancy/occupied_thresh") o.occupancy.free_thresh = 0.0;
  if (name == "occupancy/free_thresh") o.occupancy.occupied_thresh = std::nextafter(1.0, 0.0);
  // min_registrations <= window, warn_* <= fail_*.
  auto& q = o.quality;
  if (name == "quality/window") q.min_attempts = std::min(q.min_attempts, q.window);
  if (name == "quality/min_registrations") q.window = std::max(q.window, q.min_attempts);
  if (name == "quality/warn_failed") q.fail_failed = 1.0;
  if (name == "quality/fail_failed" && q.fail_failed > 0)
    q.warn_failed = std::min(q.warn_failed, q.fail_failed);
  if (name == "quality/warn_weak") q.fail_weak = 1.0;
  if (name == "quality/fail_weak" && q.fail_weak > 0)
    q.warn_weak = std::min(q.warn_weak, q.fail_weak);
}

// `o` with the parameter set to `v` (for a list: a list of one element);
// false when the field cannot hold `v` (a negative value in an unsigned
// field: that one is refused when parsed, see test_io_writers).
bool withValue(const MapperParameter& p, double v, MapperOptions& o) {
  o = MapperOptions();
  switch (p.kind) {
    case ParameterKind::Real:
      p.real(o) = v;
      break;
    case ParameterKind::Integer:
      p.set_integer(o, static_cast<long long>(v));
      if (p.get_integer(o) != static_cast<long long>(v)) return false;
      break;
    case ParameterKind::RealList:
      p.list(o) = {v};
      break;
    default:
      return false;
  }
  satisfyPartner(p.name, o);
  return true;
}

bool numeric(const MapperParameter& p) {
  return p.kind == ParameterKind::Real || p.kind == ParameterKind::Integer ||
         p.kind == ParameterKind::RealList;
}

// The value just outside the bound `b` (below a lower, above an upper one)
// and the one just inside: the bound itself when it is closed.
struct Edge {
  double outside, inside;
};
Edge edge(const MapperParameter& p, double b, bool open, bool lower) {
  const double away = lower ? -kInf : kInf;
  if (p.kind == ParameterKind::Integer) {
    const double step = lower ? -1.0 : 1.0;
    return open ? Edge{b, b - step} : Edge{b + step, b};
  }
  return open ? Edge{b, std::nextafter(b, -away)} : Edge{std::nextafter(b, away), b};
}

void expectNamedRefusal(const MapperParameter& p, const MapperOptions& o, double v) {
  const std::string m = refusal(o);
  EXPECT_NE(m.find("parameter '" + p.name + "'"), std::string::npos) << v << ": " << m;
  EXPECT_NE(m.find(p.range.text()), std::string::npos) << m;
  if (!p.unit.empty()) {
    EXPECT_NE(m.find(p.range.text() + " " + p.unit), std::string::npos) << m;
  }
}

}  // namespace

TEST(ParameterTable, EveryDefaultLiesInItsRange) {
  EXPECT_EQ(refusal(MapperOptions()), "");
  for (const auto& name : sensorProfileNames()) {
    MapperOptions o;
    o.sensor = sensorProfile(name);
    EXPECT_EQ(refusal(o), "") << name;
  }
  // Every numeric parameter declares a range narrower than "any" but the
  // free coefficients.
  for (const auto& p : mapperParameters()) {
    if (!numeric(p)) continue;
    if (p.name == "sensor/k_poly" || p.name == "sensor/k_table_value" || p.name == "sensor/k_floor")
      continue;
    EXPECT_NE(p.range.text(), "any") << p.name;
  }
}

TEST(ParameterTable, RangesAndValidateAgreeForEveryEntry) {
  size_t bounds = 0;
  for (const auto& p : mapperParameters()) {
    if (!numeric(p)) continue;
    SCOPED_TRACE(p.name);
    const ParameterRange& r = p.range;
    for (const bool lower : {true, false}) {
      const double b = lower ? r.min : r.max;
      MapperOptions o;
      if (std::isinf(b)) {
        // An infinite end is open: the infinite value itself is refused.
        if (p.kind != ParameterKind::Integer && withValue(p, b, o)) expectNamedRefusal(p, o, b);
        continue;
      }
      ++bounds;
      const Edge e = edge(p, b, lower ? r.min_open : r.max_open, lower);
      ASSERT_TRUE(withValue(p, e.inside, o));
      EXPECT_EQ(refusal(o), "") << "at " << e.inside;
      EXPECT_NO_THROW(Mapper{o}) << "at " << e.inside;
      if (withValue(p, e.outside, o)) expectNamedRefusal(p, o, e.outside);
    }
    MapperOptions o;
    if (p.kind != ParameterKind::Integer && withValue(p, std::nan(""), o))
      expectNamedRefusal(p, o, std::nan(""));
  }
  EXPECT_GT(bounds, 60u);  // every group's bounds were tried
}

TEST(ParameterTable, MessagesNameGroupRangeAndUnit) {
  MapperOptions o;
  o.unmeasured_window_xy = -1;
  EXPECT_EQ(refusal(o), "parameter 'mapper/unmeasured_window_xy': -1 is out of range (0, inf) m");
  // The two window_xy are told apart.
  o = MapperOptions();
  o.registration.window_xy = 0;
  EXPECT_EQ(refusal(o), "parameter 'registration/window_xy': 0 is out of range (0, inf) m");
  o = MapperOptions();
  o.loop_closure.window_xy = 0;
  EXPECT_EQ(refusal(o), "parameter 'loop_closure/window_xy': 0 is out of range (0, inf) m");
  o = MapperOptions();
  o.registration.window_theta = M_PI;
  EXPECT_EQ(refusal(o),
            "parameter 'registration/window_theta': 3.141592654 is out of range (0, pi) rad");
  o = MapperOptions();
  o.sensor.k_table_range = {0.1, -2.0};
  o.sensor.k_table_value = {0.9, 0.8};
  EXPECT_EQ(refusal(o),
            "parameter 'sensor/k_table_range': element 1 (-2) is out of range [0, inf) m");
  o = MapperOptions();
  o.registration.cuckoo.levy_beta = 2.5;
  EXPECT_EQ(refusal(o), "parameter 'cuckoo/levy_beta': 2.5 is out of range (0, 2]");
  // The same check guards the core's classes built without a Mapper.
  CuckooOptions c;
  c.nests = 1;
  c.max_evaluations = 1;
  try {
    CuckooSearch{c};
    ADD_FAILURE() << "nests 1 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "parameter 'cuckoo/nests': 1 is out of range [2, inf)");
  }
}

TEST(ParameterTable, CheckedPairsNameBothParameters) {
  auto both = [](const MapperOptions& o, const std::string& a, const std::string& b) {
    const std::string m = refusal(o);
    EXPECT_NE(m.find("parameter '" + a + "'"), std::string::npos) << m;
    EXPECT_NE(m.find(b), std::string::npos) << m;
  };
  MapperOptions o;
  o.registration.cuckoo.nests = 50;  // a budget below one generation
  o.registration.cuckoo.max_evaluations = 40;
  both(o, "cuckoo/max_evaluations", "cuckoo/nests");
  o = MapperOptions();
  o.loop_closure.evaluations = 10;
  both(o, "loop_closure/evaluations", "loop_closure/nests");
  o = MapperOptions();
  o.sensor.range_min = 6.0;
  both(o, "sensor/range_max", "sensor/range_min");
  o = MapperOptions();
  o.sensor.k_table_range = {1.0, 2.0};
  o.sensor.k_table_value = {0.5};
  both(o, "sensor/k_table_value", "sensor/k_table_range");
  o.sensor.k_table_range = {2.0, 1.0};
  o.sensor.k_table_value = {0.5, 0.4};
  both(o, "sensor/k_table_range", "must increase");
  o = MapperOptions();
  o.sensor.k_poly.clear();
  both(o, "sensor/k_poly", "sensor/k_table_range");
}

TEST(ParameterTable, RangeText) {
  EXPECT_EQ((ParameterRange{0, kInf, true, true}).text(), "(0, inf)");
  EXPECT_EQ((ParameterRange{0, 1, false, true}).text(), "[0, 1)");
  EXPECT_EQ((ParameterRange{0, M_PI / 4, false, true}).text(), "[0, pi/4)");
  EXPECT_EQ(ParameterRange().text(), "any");
  EXPECT_TRUE((ParameterRange{0, 1, false, false}).contains(1.0));
  EXPECT_FALSE((ParameterRange{0, 1, false, true}).contains(1.0));
  EXPECT_FALSE(ParameterRange().contains(std::nan("")));
  EXPECT_FALSE(ParameterRange().contains(kInf));
}
