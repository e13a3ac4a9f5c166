// scanRawlogEntry: reads one top-level object of an MRPT rawlog into memory
// and checks, before MRPT decodes it, every count it declares against the
// bytes that really follow and against what a laser log can hold. MRPT sizes
// its containers from such counts before it reads the elements (a corrupt
// action count in a CActionCollection grew a run to 17 GB), and some of its
// containers return null from a failed allocation.
//
// Known here (the classes the rawlog reader uses, as MRPT 2.5 reads them):
// CSensoryFrame v0-2, CActionCollection v0, CActionRobotMovement2D v4-7,
// CObservation2DRangeScan v4-7, CObservationOdometry v0-2, CPose2D v1,
// CPose3D v2-3. An object of any other class or version stops the check there:
// MRPT decodes the rest of that entry unchecked.
#pragma once

#include <mrpt/io/CStream.h>

#include <cstdint>
#include <vector>

namespace fuzzy_slam {
namespace io {

// An entry larger than this is corrupt: laser scans take kilobytes.
constexpr uint64_t kMaxRawlogEntryBytes = 64u << 20;

struct RawlogEntryScan {
  enum class Result { End, Complete, Unchecked } result = Result::End;
  // Complete: the entry is bytes[0, size). Unchecked: bytes is a prefix of
  // the entry (MRPT reads it, then the rest from the file).
  uint64_t size = 0;
};

// `bytes` holds what was read ahead of the entry (from the previous call)
// and gets the entry's bytes; after a Complete entry, the caller keeps
// bytes[size, end) for the next call. Throws std::runtime_error saying what
// is wrong (the caller adds the file and entry).
RawlogEntryScan scanRawlogEntry(mrpt::io::CStream& in, std::vector<uint8_t>& bytes);

}  // namespace io
}  // namespace fuzzy_slam
