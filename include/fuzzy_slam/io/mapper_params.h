// The one table of the mapper's tunable parameters: name -> field of
// MapperOptions, with unit and description. The offline runner's --param
// name=value, the ROS layer's private parameters (same names, e.g.
// ~registration/window_xy) and the documented table (docs/parameters.md) all
// come from this list, so a parameter is added in one place. Defaults are MapperOptions' own.
#pragma once

#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "fuzzy_slam/mapper.h"

namespace fuzzy_slam {
namespace io {

struct MapperParam {
  std::string name;  // "group/field", e.g. "registration/window_xy"
  std::string unit;  // "m", "rad", "cells", "" ...
  std::string description;
  // Parses `value` into the field; throws std::invalid_argument on a bad value.
  std::function<void(MapperOptions&, const std::string& value)> set;
  std::function<std::string(const MapperOptions&)> get;
};

const std::vector<MapperParam>& mapperParams();
const MapperParam* findMapperParam(const std::string& name);

// Throws std::invalid_argument "parameter 'name': why" for unknown names and
// bad values. "sensor/profile" replaces every sensor/* field with the
// profile's values, so it is applied before other sensor fields (see
// applyParams).
void applyParam(MapperOptions& options, const std::string& name, const std::string& value);
// Applies sensor/profile first, then the rest in order, then validates the
// result (core validate(), std::invalid_argument naming the bad parameter).
void applyParams(MapperOptions& options,
                 const std::vector<std::pair<std::string, std::string>>& params);
// Splits "name=value"; throws std::invalid_argument without '='.
std::pair<std::string, std::string> splitAssignment(const std::string& text);

// Markdown table: name | unit | default | description (defaults of `defaults`).
std::string mapperParamsMarkdown(const MapperOptions& defaults = MapperOptions());

}  // namespace io
}  // namespace fuzzy_slam
