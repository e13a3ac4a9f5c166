#include "fuzzy_slam/io/state_file.h"

#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>

namespace fuzzy_slam {
namespace io {
namespace {

constexpr char kMagic[8] = {'F', 'Z', 'S', 'L', 'A', 'M', 'S', 'T'};
constexpr char kEndMark[8] = {'F', 'Z', 'S', 'L', 'A', 'M', 'E', 'N'};

template <typename T>
void putLe(std::vector<uint8_t>& out, T v) {
  for (size_t i = 0; i < sizeof(T); ++i) out.push_back(static_cast<uint8_t>(v >> (8 * i)));
}

template <typename T>
T getLe(const uint8_t* p) {
  T v = 0;
  for (size_t i = 0; i < sizeof(T); ++i) v |= static_cast<T>(p[i]) << (8 * i);
  return v;
}

uint32_t crcOf(const std::vector<uint8_t>& bytes) {
  uLong crc = crc32(0L, Z_NULL, 0);
  // zlib takes at most uInt bytes at a time.
  for (size_t at = 0; at < bytes.size();) {
    const uInt n = static_cast<uInt>(std::min<size_t>(bytes.size() - at, 1u << 30));
    crc = crc32(crc, bytes.data() + at, n);
    at += n;
  }
  return static_cast<uint32_t>(crc);
}

}  // namespace

const std::vector<uint8_t>& StateFile::section(const std::string& name) const {
  for (const StateSection& s : sections)
    if (s.name == name) return s.bytes;
  throw StateFileError(path + ": no section '" + name + "' in the state file");
}

bool StateFile::has(const std::string& name) const {
  for (const StateSection& s : sections)
    if (s.name == name) return true;
  return false;
}

void writeStateFile(const std::string& path, const std::vector<StateSection>& sections) {
  std::vector<uint8_t> head(kMagic, kMagic + 8);
  putLe<uint32_t>(head, kStateFormatVersion);
  putLe<uint32_t>(head, static_cast<uint32_t>(sections.size()));
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw StateFileError(path + ": cannot write (" + std::strerror(errno) + ")");
    out.write(reinterpret_cast<const char*>(head.data()), head.size());
    for (const StateSection& s : sections) {
      if (s.name.size() > 0xffff) throw StateFileError(path + ": section name too long");
      std::vector<uint8_t> h;
      putLe<uint16_t>(h, static_cast<uint16_t>(s.name.size()));
      h.insert(h.end(), s.name.begin(), s.name.end());
      putLe<uint64_t>(h, s.bytes.size());
      putLe<uint32_t>(h, crcOf(s.bytes));
      out.write(reinterpret_cast<const char*>(h.data()), h.size());
      out.write(reinterpret_cast<const char*>(s.bytes.data()), s.bytes.size());
    }
    out.write(kEndMark, 8);
    out.flush();
    if (!out) {
      std::remove(tmp.c_str());
      throw StateFileError(path + ": write failed (" + std::strerror(errno) + ")");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmp.c_str());
    throw StateFileError(path + ": cannot write (" + why + ")");
  }
}

StateFile readStateFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw StateFileError(path + ": cannot open (" + std::strerror(errno) + ")");
  const std::vector<uint8_t> all((std::istreambuf_iterator<char>(in)),
                                 std::istreambuf_iterator<char>());
  auto fail = [&](const std::string& what) -> StateFileError {
    return StateFileError(path + ": " + what);
  };
  if (all.size() < 16 || std::memcmp(all.data(), kMagic, 8) != 0)
    throw fail("not a fuzzy_slam state file (no FZSLAMST mark at its start)");
  StateFile file;
  file.path = path;
  file.version = getLe<uint32_t>(all.data() + 8);
  const bool newer = file.version > kStateFormatVersion || file.version == 0;
  if (newer || file.version < kOldestStateFormatVersion)
    throw fail("state format version " + std::to_string(file.version) + ", this build reads " +
               std::to_string(kOldestStateFormatVersion) + " to " +
               std::to_string(kStateFormatVersion) +
               (newer ? ": written by a newer fuzzy_slam?"
                      : ": written by an older fuzzy_slam (version 1 held the map cell by cell "
                        "without loop closure; this build keeps its scans instead): map the log "
                        "again to save it"));
  const uint32_t n = getLe<uint32_t>(all.data() + 12);
  size_t at = 16;
  auto need = [&](size_t bytes, const std::string& what) {
    if (all.size() - at < bytes)
      throw fail("truncated: " + what + " ends at byte " + std::to_string(at + bytes) +
                 " of a file of " + std::to_string(all.size()));
  };
  for (uint32_t k = 0; k < n; ++k) {
    const std::string nth = "section " + std::to_string(k + 1) + " of " + std::to_string(n);
    need(2, nth + "'s name");
    const uint16_t len = getLe<uint16_t>(all.data() + at);
    at += 2;
    need(len + 12u, nth + "'s header");
    StateSection s;
    s.name.assign(reinterpret_cast<const char*>(all.data() + at), len);
    at += len;
    const uint64_t size = getLe<uint64_t>(all.data() + at);
    const uint32_t crc = getLe<uint32_t>(all.data() + at + 8);
    at += 12;
    if (size > all.size() - at)
      throw fail("truncated: section '" + s.name + "' holds " + std::to_string(size) +
                 " bytes, the file has " + std::to_string(all.size() - at) + " left");
    s.bytes.assign(all.begin() + at, all.begin() + at + size);
    at += size;
    if (crcOf(s.bytes) != crc) throw fail("section '" + s.name + "' is corrupt (CRC mismatch)");
    file.sections.push_back(std::move(s));
  }
  if (all.size() - at < 8) throw fail("truncated: no end mark after the last section");
  if (std::memcmp(all.data() + at, kEndMark, 8) != 0 || all.size() != at + 8)
    throw fail("not a complete state file (no end mark after section " + std::to_string(n) + ")");
  return file;
}

void StateWriter::u16(uint16_t v) {
  putLe(bytes_, v);
}
void StateWriter::u32(uint32_t v) {
  putLe(bytes_, v);
}
void StateWriter::u64(uint64_t v) {
  putLe(bytes_, v);
}
void StateWriter::f32(float v) {
  uint32_t bits;
  std::memcpy(&bits, &v, 4);
  u32(bits);
}
void StateWriter::f64(double v) {
  uint64_t bits;
  std::memcpy(&bits, &v, 8);
  u64(bits);
}
void StateWriter::str(const std::string& s) {
  u64(s.size());
  bytes_.insert(bytes_.end(), s.begin(), s.end());
}
void StateWriter::f32s(const std::vector<float>& v) {
  u64(v.size());
  for (float x : v) f32(x);
}
void StateWriter::u16s(const std::vector<uint16_t>& v) {
  u64(v.size());
  for (uint16_t x : v) u16(x);
}

StateReader::StateReader(const StateFile& file, const std::string& section)
    : bytes_(file.section(section)), where_(file.path + ": section '" + section + "'") {}

void StateReader::fail(const std::string& what) const {
  throw StateFileError(where_ + ": " + what + " at byte " + std::to_string(pos_) + " of " +
                       std::to_string(bytes_.size()));
}

const uint8_t* StateReader::take(size_t n) {
  if (bytes_.size() - pos_ < n) fail("read past the end");
  const uint8_t* p = bytes_.data() + pos_;
  pos_ += n;
  return p;
}

uint8_t StateReader::u8() {
  return *take(1);
}
uint16_t StateReader::u16() {
  return getLe<uint16_t>(take(2));
}
uint32_t StateReader::u32() {
  return getLe<uint32_t>(take(4));
}
uint64_t StateReader::u64() {
  return getLe<uint64_t>(take(8));
}
float StateReader::f32() {
  const uint32_t bits = u32();
  float v;
  std::memcpy(&v, &bits, 4);
  return v;
}
double StateReader::f64() {
  const uint64_t bits = u64();
  double v;
  std::memcpy(&v, &bits, 8);
  return v;
}

size_t StateReader::count(size_t item_bytes) {
  const uint64_t n = u64();
  if (item_bytes > 0 && n > (bytes_.size() - pos_) / item_bytes)
    fail("a count of " + std::to_string(n) + " items larger than the bytes left");
  return static_cast<size_t>(n);
}

std::string StateReader::str() {
  const size_t n = count(1);
  const uint8_t* p = take(n);
  return std::string(reinterpret_cast<const char*>(p), n);
}

std::vector<float> StateReader::f32s() {
  std::vector<float> v(count(4));
  for (float& x : v) x = f32();
  return v;
}

std::vector<uint16_t> StateReader::u16s() {
  std::vector<uint16_t> v(count(2));
  for (uint16_t& x : v) x = u16();
  return v;
}

void StateReader::expectEnd() const {
  if (!atEnd()) fail(std::to_string(bytes_.size() - pos_) + " bytes left unread");
}

}  // namespace io
}  // namespace fuzzy_slam
