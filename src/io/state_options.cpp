#include "fuzzy_slam/io/state_options.h"

#include <stdexcept>

#include "fuzzy_slam/parameter_table.h"

namespace fuzzy_slam {
namespace io {
namespace {

constexpr const char* kSection = "options";

void writeValue(StateWriter& w, const MapperParameter& p, const MapperOptions& o) {
  MapperOptions& rw = const_cast<MapperOptions&>(o);  // the accessors hand out references
  switch (p.kind) {
    case ParameterKind::Real:
      w.f64(p.real(rw));
      return;
    case ParameterKind::Integer:
      w.u64(static_cast<uint64_t>(p.get_integer(o)));
      return;
    case ParameterKind::Boolean:
      w.u8(p.flag(rw) ? 1 : 0);
      return;
    case ParameterKind::RealList: {
      const std::vector<double>& v = p.list(rw);
      w.u64(v.size());
      for (double x : v) w.f64(x);
      return;
    }
    case ParameterKind::Choice:
      w.str(p.get_choice(o));
      return;
  }
}

// Reads one value into `o`, checked against the parameter's range.
void readValue(StateReader& r, const MapperParameter& p, MapperOptions& o) {
  switch (p.kind) {
    case ParameterKind::Real: {
      const double v = r.f64();
      p.check(v);
      p.real(o) = v;
      return;
    }
    case ParameterKind::Integer: {
      const long long v = static_cast<long long>(r.u64());
      p.check(static_cast<double>(v));
      p.set_integer(o, v);
      return;
    }
    case ParameterKind::Boolean:
      p.flag(o) = r.u8() != 0;
      return;
    case ParameterKind::RealList: {
      std::vector<double> v(r.count(8));
      for (size_t i = 0; i < v.size(); ++i) {
        v[i] = r.f64();
        p.check(v[i], static_cast<int>(i));
      }
      p.list(o) = v;
      return;
    }
    case ParameterKind::Choice:
      p.choose(o, r.str());
      return;
  }
}

}  // namespace

StateSection optionsSection(const MapperOptions& options) {
  StateWriter w;
  const auto& table = mapperParameters();
  w.u32(static_cast<uint32_t>(table.size()));
  for (const MapperParameter& p : table) {
    w.str(p.name);
    w.u8(static_cast<uint8_t>(p.kind));
    writeValue(w, p, options);
  }
  return {kSection, w.take()};
}

MapperOptions optionsFromState(const StateFile& file) {
  StateReader r(file, kSection);
  MapperOptions o;
  const uint32_t n = r.u32();
  std::string name;
  try {
    for (uint32_t i = 0; i < n; ++i) {
      name = r.str();
      const uint8_t kind = r.u8();
      const MapperParameter* p = findMapperParameter(name);
      if (!p)
        throw std::invalid_argument("parameter '" + name +
                                    "' is not known to this build (a newer fuzzy_slam?)");
      if (kind != static_cast<uint8_t>(p->kind))
        throw std::invalid_argument("parameter '" + name + "' is stored as another kind of value");
      readValue(r, *p, o);
    }
    r.expectEnd();
    validate(o);
  } catch (const std::invalid_argument& e) {
    throw StateFileError(file.path + ": section 'options': " + e.what());
  }
  return o;
}

}  // namespace io
}  // namespace fuzzy_slam
