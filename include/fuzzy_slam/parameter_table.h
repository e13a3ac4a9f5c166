// The one declaration of every tunable mapper parameter: its name
// ("group/field"), unit, allowed range and description, bound to its field.
// The range checks of each options struct's validate() run over these
// entries, and the text interfaces (the offline runner's --param, the ROS
// parameters, --list-params) parse and print against the same entries
// (io/mapper_params.h), so a range is written once. Checks that relate two
// parameters (k_table sizes, evaluations >= nests) are explicit code in the
// validate() of their struct and name both.
#pragma once

#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "fuzzy_slam/mapper.h"

namespace fuzzy_slam {

// An interval of the real line; an infinite end is always open.
struct ParameterRange {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_open = true;
  bool max_open = true;

  bool contains(double v) const;  // false for NaN
  std::string text() const;       // "[0, 1)", "(0, inf)", "(0, pi)", "any"
};

enum class ParameterKind { Real, Integer, Boolean, RealList, Choice };

// One parameter of the options struct `Options`. Only the accessors of its
// kind are set.
template <typename Options>
struct Parameter {
  std::string name;  // "group/field", e.g. "registration/window_xy"
  std::string unit;  // "m", "rad", "s", "cells", "" (none)
  std::string description;
  ParameterKind kind = ParameterKind::Real;
  ParameterRange range;              // Real, Integer, and every element of a RealList
  std::vector<std::string> choices;  // Choice: the accepted values

  std::function<double&(Options&)> real;
  std::function<std::vector<double>&(Options&)> list;
  std::function<bool&(Options&)> flag;
  std::function<long long(const Options&)> get_integer;
  std::function<void(Options&, long long)> set_integer;
  long long integer_max = 0;  // the largest value the field's integer type holds
  std::function<std::string(const Options&)> get_choice;
  std::function<void(Options&, const std::string&)> set_choice;  // one of `choices`

  // Throw std::invalid_argument "parameter 'group/field': V is out of range
  // R unit" when `v` (element `index` of a list, -1 for a scalar) is outside.
  void check(double v, int index = -1) const;
  // The same for the field's value in `o` (nothing to check for Boolean and
  // Choice, whose fields hold a valid value by type).
  void checkField(const Options& o) const;
  // Sets a Choice; throws naming the parameter and its choices otherwise.
  void choose(Options& o, const std::string& value) const;
};

// "parameter 'name': why" as std::invalid_argument, the form of every
// parameter error.
[[noreturn]] void throwParameterError(const std::string& name, const std::string& why);
// For a pair of integer parameters (checked per CuckooSearch, so no string is
// built unless it throws): throws "parameter 'name': V is below
// other_name (W)" when value < other.
void requireNotBelow(const char* name, long long value, const char* other_name, long long other);
// A value as the messages print it (%.10g).
std::string parameterNumber(double v);

// The tables per options struct, each entry named by its full parameter name.
const std::vector<Parameter<SensorProfile>>& sensorParameters();
const std::vector<Parameter<LocalMapOptions>>& localMapParameters();
const std::vector<Parameter<RegistrationOptions>>& registrationParameters();  // without cuckoo/*
const std::vector<Parameter<CuckooOptions>>& cuckooParameters();
const std::vector<Parameter<LoopClosureOptions>>& loopClosureParameters();
const std::vector<Parameter<OccupancyRule>>& occupancyParameters();
const std::vector<Parameter<OdometryErrorModel>>& odometryErrorParameters();
const std::vector<Parameter<QualityOptions>>& qualityParameters();
const std::vector<Parameter<RelocalizationOptions>>& relocalizationParameters();

// Every parameter, as fields of MapperOptions (the tables above with the
// mapper/* group): the order of --list-params.
using MapperParameter = Parameter<MapperOptions>;
const std::vector<MapperParameter>& mapperParameters();
const MapperParameter* findMapperParameter(const std::string& name);

// checkField() for every entry of `table`.
template <typename Options>
void checkRanges(const std::vector<Parameter<Options>>& table, const Options& o) {
  for (const auto& p : table) p.checkField(o);
}

}  // namespace fuzzy_slam
