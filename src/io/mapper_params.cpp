#include "fuzzy_slam/io/mapper_params.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <stdexcept>

#include "text_tokens.h"

namespace fuzzy_slam {
namespace io {

namespace {

double toDouble(const std::string& name, const std::string& v) {
  double d;
  if (!parseNumber(v, d)) throwParameterError(name, "'" + v + "' is not a finite number");
  return d;
}

long long toInteger(const MapperParameter& p, const std::string& v) {
  char* end = nullptr;
  errno = 0;
  const long long i = std::strtoll(v.c_str(), &end, 10);
  if (v.empty() || errno != 0 || end != v.c_str() + v.size())
    throwParameterError(p.name, "'" + v + "' is not an integer");
  p.check(static_cast<double>(i));
  if (i > p.integer_max)
    throwParameterError(
        p.name, v + " is more than the field holds (" + std::to_string(p.integer_max) + ")");
  return i;
}

std::vector<double> toList(const MapperParameter& p, const std::string& v) {
  std::string s = v;
  for (char& c : s)
    if (c == ',' || c == '[' || c == ']') c = ' ';
  std::vector<double> out;
  for (const auto& t : splitWhitespace(s)) {
    out.push_back(toDouble(p.name, t));
    p.check(out.back(), static_cast<int>(out.size() - 1));
  }
  return out;
}

std::string fmt(double v) {
  std::ostringstream o;
  o.precision(6);
  o << v;
  return o.str();
}

MapperOptions& writable(const MapperOptions& o) {
  return const_cast<MapperOptions&>(o);
}

}  // namespace

std::string paramText(const MapperParameter& p, const MapperOptions& o) {
  switch (p.kind) {
    case ParameterKind::Real:
      return fmt(p.real(writable(o)));
    case ParameterKind::Integer:
      return std::to_string(p.get_integer(o));
    case ParameterKind::Boolean:
      return p.flag(writable(o)) ? "true" : "false";
    case ParameterKind::RealList: {
      std::string s;
      for (double v : p.list(writable(o))) s += (s.empty() ? "" : ",") + fmt(v);
      return s;
    }
    case ParameterKind::Choice:
      return p.get_choice(o);
  }
  return "";
}

void setParamText(const MapperParameter& p, MapperOptions& o, const std::string& value) {
  switch (p.kind) {
    case ParameterKind::Real: {
      const double d = toDouble(p.name, value);
      p.check(d);
      p.real(o) = d;
      return;
    }
    case ParameterKind::Integer:
      p.set_integer(o, toInteger(p, value));
      return;
    case ParameterKind::Boolean:
      if (value == "true" || value == "1")
        p.flag(o) = true;
      else if (value == "false" || value == "0")
        p.flag(o) = false;
      else
        throwParameterError(p.name, "'" + value + "' is not a boolean (true, false, 1, 0)");
      return;
    case ParameterKind::RealList:
      p.list(o) = toList(p, value);
      return;
    case ParameterKind::Choice:
      p.choose(o, value);
      return;
  }
}

void applyParam(MapperOptions& options, const std::string& name, const std::string& value) {
  const MapperParameter* p = findMapperParameter(name);
  if (!p)
    throwParameterError(name,
                        "unknown parameter (fuzzy_slam_offline --list-params shows them all)");
  setParamText(*p, options, value);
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

std::string acceptedValues(const MapperParameter& p) {
  switch (p.kind) {
    case ParameterKind::Real:
      return p.range.text();
    case ParameterKind::Integer:
      return "integer " + p.range.text();
    case ParameterKind::Boolean:
      return "true, false";
    case ParameterKind::RealList:
      return p.range.text() == "any" ? "any" : "each " + p.range.text();
    case ParameterKind::Choice: {
      std::string s;
      for (const auto& c : p.choices) s += (s.empty() ? "" : ", ") + c;
      return s;
    }
  }
  return "";
}

std::string mapperParamsMarkdown(const MapperOptions& defaults) {
  std::ostringstream o;
  o << "| parameter | unit | default | range | description |\n|---|---|---|---|---|\n";
  for (const auto& p : mapperParameters()) {
    std::string def = paramText(p, defaults);
    if (p.unit.rfind("rad", 0) == 0)  // rad, rad/m: also in degrees
      def += " (" + fmt(std::stod(def) * 180.0 / M_PI) + " deg" + p.unit.substr(3) + ")";
    o << "| `" << p.name << "` | " << p.unit << " | " << def << " | " << acceptedValues(p) << " | "
      << p.description << " |\n";
  }
  return o.str();
}

}  // namespace io
}  // namespace fuzzy_slam
