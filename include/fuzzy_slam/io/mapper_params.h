// Text in and out of the mapper's parameter table (fuzzy_slam/parameter_table.h):
// the offline runner's --param name=value, the ROS layer's private parameters
// (same names, e.g. ~registration/window_xy) and --list-params (docs/parameters.md) all go
// through here. A value is checked against its entry's range as it is parsed, with the
// core validate()'s message. Defaults are MapperOptions' own.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "fuzzy_slam/parameter_table.h"

namespace fuzzy_slam {
namespace io {

// The field's value in `o` as text: "0.15", "true", "urg04lx", "0.1,8,20".
std::string paramText(const MapperParameter& p, const MapperOptions& o);
// Parses `value` into the field; throws std::invalid_argument
// "parameter 'group/name': why" when it is not of the parameter's kind or out
// of its range.
void setParamText(const MapperParameter& p, MapperOptions& o, const std::string& value);

// The same by name; an unknown name throws too. "sensor/profile" replaces
// every sensor/* field with the profile's values, so it is applied before
// other sensor fields (see applyParams).
void applyParam(MapperOptions& options, const std::string& name, const std::string& value);
// Applies sensor/profile first, then the rest in order, then validates the
// result (core validate(), which also checks what relates two parameters).
void applyParams(MapperOptions& options,
                 const std::vector<std::pair<std::string, std::string>>& params);
// Splits "name=value"; throws std::invalid_argument without '='.
std::pair<std::string, std::string> splitAssignment(const std::string& text);

// What the parameter accepts, as --list-params prints it: "(0, inf)",
// "integer [2, inf)", "true, false", "odometry, cmd_vel, ...", "each [0, inf)"
// (every element of a list).
std::string acceptedValues(const MapperParameter& p);
// Markdown table: name | unit | default | range | description (defaults of `defaults`).
std::string mapperParamsMarkdown(const MapperOptions& defaults = MapperOptions());

}  // namespace io
}  // namespace fuzzy_slam
