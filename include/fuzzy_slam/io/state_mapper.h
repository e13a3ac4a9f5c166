// A mapper's whole state in a state file (io/state_file.h), to continue
// mapping later (issue 21). Sections, each encoded and decoded here:
//   options     every parameter (io/state_options.h)
//   tracking    what addScan tracks from scan to scan (MapperTracking)
//   trajectory  stamp, laser and base pose, score per placed scan
//   pose_graph  nodes, edges (measurement, information, kind, weight)
//   submaps     anchor, corrections, kept scans (CompactScan), footprints,
//               path bookkeeping, whether it has a matching layer (drawn
//               again from its scans on load, as it was made)
//   loops       the loop candidate log
//   path        per trajectory entry its submap and grid-frame base pose,
//               the open submap's hit points, counters
//   scans       loop closure off: every integrated scan (CompactScan) at its
//               map-frame laser pose (on: the submaps keep them)
//   previous    the last scan's map (registration/reference previous_scan)
// The map itself is not stored: on load it is drawn from the kept scans, the
// submaps' at the graph's poses or these in order, as mapping drew it.
// A file is decoded whole into a fresh Mapper, which the caller then takes:
// a file whose sections disagree (an edge naming a node that does not
// exist, a trajectory longer than the submaps' path) is refused, naming
// what disagrees, and nothing is half-loaded.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "fuzzy_slam/io/state_file.h"
#include "fuzzy_slam/mapper.h"

namespace fuzzy_slam {
namespace io {

// The sections of `mapper` as it is. The map is not among them (a load draws
// it whole from the kept scans), so they load into the same mapper with or
// without settle() first.
std::vector<StateSection> mapperSections(const Mapper& mapper);
// Settles `mapper` (Mapper::settle: the map drawn whole, so that it goes on
// as the loaded one will, bit for bit) and writes it to `path`. Throws
// StateFileError.
void saveMapperState(const std::string& path, Mapper& mapper);

// A mapper with the file's options and state; given the run's options,
// with the parameters the run chooses (runChooses) taken from them. Throws
// StateFileError naming the file: the container's refusals (truncated,
// corrupt, foreign, newer), a section that does not decode, or sections that
// disagree.
std::unique_ptr<Mapper> mapperFromState(const StateFile& file, const MapperOptions* run = nullptr);
std::unique_ptr<Mapper> loadMapperState(const std::string& path,
                                        const MapperOptions* run = nullptr);

// The parameters a run chooses over a loaded state's, since they do not shape
// the saved map: mapper/mode (map on, or localize in it) and relocalization/*
// (how the global search places the robot in it).
bool runChooses(const std::string& parameter);

// A loaded mapper goes on with a new log in the run's `mode`: localization
// in the frozen map, the pose unknown (Mapper::startLocalization; `start` not
// used); mapping from `start` (Mapper::resumeAt) or, none given, from where
// the global search places its first scans in the saved map
// (Mapper::resumeByRelocalization). The one place where a start is decided.
void startFromState(Mapper& mapper, MapperMode mode, const std::optional<Pose2D>& start);

// The parameters `requested` sets otherwise than the state's `saved`
// ("name: VALUE (state) vs VALUE (requested)"), for the message that the
// state's options win: they shaped the saved map and submaps. Not those the
// run chooses (runChooses).
std::vector<std::string> optionDifferences(const MapperOptions& saved,
                                           const MapperOptions& requested);

}  // namespace io
}  // namespace fuzzy_slam
