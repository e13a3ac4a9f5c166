// checkBagStructure: walks a ROS bag (format 2.0) the way rosbag will read it
// and checks every length, offset and op code against the file before rosbag
// sees it. rosbag's own parser trusts them: a record header whose field length
// runs past the header makes ros::Header::parse read out of bounds, an index
// offset into a chunk is used without a bounds check, and a cut file ends in
// "wanted 4 bytes, read 0 bytes". Checked here: the version line, the file
// header, the connection and chunk-info records at the index position, each
// chunk (decompressed: none, bz2, lz4) and its index records, and the record
// every index entry points to.
#pragma once

#include <cstdint>
#include <string>

namespace fuzzy_slam {
namespace io {

// Largest uncompressed chunk accepted (rosbag writes 768 KB chunks by default):
// a corrupt size field must not make anyone allocate gigabytes.
constexpr uint32_t kMaxBagChunkBytes = 256u << 20;

// Throws std::runtime_error "PATH: truncated bag: ..." or "PATH: corrupt bag:
// ..." naming the record and its byte offset.
void checkBagStructure(const std::string& path);

}  // namespace io
}  // namespace fuzzy_slam
