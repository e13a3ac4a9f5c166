// The state file's container (issue 21): what mapping or localization needs
// to continue, as named sections in one binary file.
//
//   "FZSLAMST"  magic, 8 bytes
//   u32         format version (kStateFormatVersion)
//   u32         number of sections
//   per section: u16 name length, name, u64 byte length, u32 CRC-32, bytes
//   "FZSLAMEN"  end mark
//
// Little-endian throughout. The encoding is our own (StateWriter /
// StateReader below) rather than MRPT's CArchive: every length is checked
// against what is left before anything is allocated, so a corrupt file ends in
// an error, never in a runaway allocation. A file is read and checked whole
// (magic, version, CRCs, end mark) before a caller decodes any section, so a
// truncated, foreign, older or newer file is refused and nothing is half-loaded.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace fuzzy_slam {
namespace io {

// Version 2: without loop closure the map is kept as its integrated scans
// (section "scans"), no longer cell by cell (section "map" of version 1).
// Older versions are refused, naming the version.
constexpr uint32_t kStateFormatVersion = 2;
constexpr uint32_t kOldestStateFormatVersion = 2;

// Errors name the file and what is wrong with it.
class StateFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct StateSection {
  std::string name;
  std::vector<uint8_t> bytes;
};

struct StateFile {
  uint32_t version = kStateFormatVersion;
  std::vector<StateSection> sections;
  // The section's bytes; throws StateFileError when there is none of `name`.
  const std::vector<uint8_t>& section(const std::string& name) const;
  bool has(const std::string& name) const;
  std::string path;  // where it was read from (for messages)
};

// Writes to `path` through a temporary file in the same folder renamed at the
// end: an interrupted save leaves the previous file intact. Throws
// StateFileError when the folder cannot be written.
void writeStateFile(const std::string& path, const std::vector<StateSection>& sections);
// Throws StateFileError: not a state file, a format version this build does
// not read (older or newer), truncated (at which section), a checksum mismatch (in which).
StateFile readStateFile(const std::string& path);

// Appends little-endian values to a section's bytes.
class StateWriter {
 public:
  void u8(uint8_t v) { bytes_.push_back(v); }
  void u16(uint16_t v);
  void u32(uint32_t v);
  void u64(uint64_t v);
  void i32(int32_t v) { u32(static_cast<uint32_t>(v)); }
  void f32(float v);
  void f64(double v);
  void str(const std::string& s);
  void f32s(const std::vector<float>& v);
  void u16s(const std::vector<uint16_t>& v);
  std::vector<uint8_t> take() { return std::move(bytes_); }

 private:
  std::vector<uint8_t> bytes_;
};

// Reads what StateWriter wrote; every read past the end, and every count
// larger than the bytes left, throws StateFileError naming the section.
class StateReader {
 public:
  StateReader(const StateFile& file, const std::string& section);
  uint8_t u8();
  uint16_t u16();
  uint32_t u32();
  uint64_t u64();
  int32_t i32() { return static_cast<int32_t>(u32()); }
  float f32();
  double f64();
  std::string str();
  std::vector<float> f32s();
  std::vector<uint16_t> u16s();
  // A count of items of `item_bytes` each, checked against the bytes left.
  size_t count(size_t item_bytes);
  bool atEnd() const { return pos_ == bytes_.size(); }
  // Throws unless every byte was read (a section longer than its decoder).
  void expectEnd() const;

 private:
  const uint8_t* take(size_t n);
  [[noreturn]] void fail(const std::string& what) const;
  const std::vector<uint8_t>& bytes_;
  size_t pos_ = 0;
  std::string where_;
};

}  // namespace io
}  // namespace fuzzy_slam
