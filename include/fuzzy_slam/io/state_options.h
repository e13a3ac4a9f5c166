// The "options" section of a state file (io/state_file.h): every parameter of
// the mapper's table (parameter_table.h) by name, its value stored exactly
// (reals as binary doubles, not as the 6-digit text --list-params prints), so
// a resumed run is shaped by the same options as the one that saved it.
#pragma once

#include "fuzzy_slam/io/state_file.h"
#include "fuzzy_slam/mapper.h"

namespace fuzzy_slam {
namespace io {

StateSection optionsSection(const MapperOptions& options);
// The options the file was written with: defaults for parameters it does not
// name (an older file), sensor/profile applied first. Throws StateFileError
// naming the file and the parameter for a name this build does not know, a
// value of another kind, out of range, or options that fail validate().
MapperOptions optionsFromState(const StateFile& file);

}  // namespace io
}  // namespace fuzzy_slam
