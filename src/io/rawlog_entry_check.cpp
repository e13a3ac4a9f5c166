#include "rawlog_entry_check.h"

#include <cstring>
#include <stdexcept>
#include <string>

namespace fuzzy_slam {
namespace io {

namespace {

// Bounds of what a laser log holds; a count beyond is a corrupt field.
constexpr uint32_t kMaxObjectsPerContainer = 65536;  // observations in a frame, actions
constexpr uint32_t kMaxBeams = 1000000;
constexpr uint32_t kMaxLabelBytes = 65536;
constexpr int32_t kMaxMotionParticles = 1000000;  // MRPT's default is 300
constexpr int kMaxDepth = 8;
constexpr uint8_t kEndFlag = 0x88;

struct Truncated : std::runtime_error {
  using std::runtime_error::runtime_error;
};
// An object this check does not know: MRPT decodes it.
struct Unknown {};

// The entry's bytes, read from the file on demand.
class Cursor {
 public:
  Cursor(mrpt::io::CStream& in, std::vector<uint8_t>& bytes) : in_(in), bytes_(bytes) {}

  // Makes sure n bytes follow the read position (reading them into the
  // entry), without allocating more than the file holds.
  void need(uint64_t n, const std::string& what) {
    if (pos_ + n <= bytes_.size()) return;
    if (pos_ + n > kMaxRawlogEntryBytes)
      throw std::runtime_error(what + " needs " + std::to_string(n) +
                               " bytes: the entry would exceed " +
                               std::to_string(kMaxRawlogEntryBytes >> 20) + " MB");
    while (bytes_.size() < pos_ + n) {
      const size_t want = std::min<uint64_t>(pos_ + n - bytes_.size(), 1 << 16);
      const size_t old = bytes_.size();
      bytes_.resize(old + want);
      const size_t got = in_.Read(bytes_.data() + old, want);
      // gzread's -1 for a corrupt stream arrives as a huge size_t.
      if (got > want) {
        bytes_.resize(old);
        throw std::runtime_error("read error: the compressed stream is corrupt");
      }
      bytes_.resize(old + got);
      if (got == 0)
        throw Truncated(what + " needs " + std::to_string(n) + " bytes; the file ends after " +
                        std::to_string(bytes_.size() - pos_));
    }
  }
  template <typename T>
  T get(const std::string& what) {
    need(sizeof(T), what);
    T v;
    std::memcpy(&v, bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  void skip(uint64_t n, const std::string& what) {
    need(n, what);
    pos_ += n;
  }
  uint64_t pos() const { return pos_; }
  bool atEnd() {
    if (pos_ < bytes_.size()) return false;
    uint8_t b;
    const size_t got = in_.Read(&b, 1);
    if (got > 1) throw std::runtime_error("read error: the compressed stream is corrupt");
    if (got != 1) return true;
    bytes_.push_back(b);
    return false;
  }

 private:
  mrpt::io::CStream& in_;
  std::vector<uint8_t>& bytes_;
  uint64_t pos_ = 0;
};

class EntryCheck {
 public:
  explicit EntryCheck(Cursor& c) : c_(c) {}

  // One serialized object: (0x80 | name length), name, version, data, 0x88.
  // Returns its class name.
  std::string object(int depth) {
    if (depth > kMaxDepth) throw std::runtime_error("objects nested deeper than any rawlog's");
    const uint8_t len = c_.get<uint8_t>("object header");
    if (!(len & 0x80)) throw Unknown();  // the pre-0.5.5 format
    const size_t n = len & 0x7f;
    if (n > 120) throw std::runtime_error("class name of " + std::to_string(n) + " characters");
    c_.need(n, "class name");
    std::string name(n, '\0');
    for (size_t i = 0; i < n; ++i) name[i] = static_cast<char>(c_.get<uint8_t>("class name"));
    // MRPT 2 writes "mrpt::obs::CSensoryFrame", older versions "CSensoryFrame".
    if (name != "nullptr") body(shortName(name), c_.get<uint8_t>(name + " version"), depth);
    if (c_.get<uint8_t>(name + " end flag") != kEndFlag)
      throw std::runtime_error(name + " does not end with the end-of-object flag");
    return name;
  }

 private:
  uint32_t count(uint32_t max, uint64_t min_bytes_each, const std::string& what) {
    const uint32_t n = c_.get<uint32_t>(what + " count");
    if (n > max)
      throw std::runtime_error(what + ": count " + std::to_string(n) + ", more than " +
                               std::to_string(max));
    c_.need(n * min_bytes_each, what);  // the elements are there before anyone allocates them
    return n;
  }
  void objects(const std::string& what, int depth) {
    const uint32_t n = count(kMaxObjectsPerContainer, 3, what);
    for (uint32_t i = 0; i < n; ++i) object(depth + 1);
  }
  static std::string shortName(const std::string& name) {
    const size_t colons = name.rfind("::");
    return colons == std::string::npos ? name : name.substr(colons + 2);
  }
  void expect(const std::string& got, const char* want) {
    if (shortName(got) != want) throw Unknown();
  }
  void pose2d(int depth) {
    // Inside a known class the pose's class is fixed: anything else is left
    // to MRPT, which says what it expected.
    expect(peekName(), "CPose2D");
    object(depth + 1);
  }
  void pose3d(int depth) {
    expect(peekName(), "CPose3D");
    object(depth + 1);
  }
  // The class name of the object at the read position, without consuming it.
  std::string peekName() {
    c_.need(1, "object header");
    Cursor probe = c_;
    const uint8_t len = probe.get<uint8_t>("object header");
    if (!(len & 0x80) || (len & 0x7f) > 120) return "";
    std::string name;
    for (size_t i = 0; i < size_t(len & 0x7f); ++i)
      name += static_cast<char>(probe.get<uint8_t>("class name"));
    return name;
  }
  void label(const std::string& what) { c_.skip(count(kMaxLabelBytes, 1, what), what); }

  void body(const std::string& name, uint8_t v, int depth) {
    if (name == "CSensoryFrame" && v <= 2) {
      if (v < 2) c_.skip(4, "frame ID");
      if (v == 0) c_.skip(8, "frame timestamp");
      objects("observations", depth);
    } else if (name == "CActionCollection" && v == 0) {
      objects("actions", depth);
    } else if (name == "CPose2D" && v == 1) {
      c_.skip(3 * 8, "CPose2D");
    } else if (name == "CPose3D" && v == 2) {
      c_.skip(7 * 8, "CPose3D");  // x, y, z and a quaternion
    } else if (name == "CPose3D" && v == 3) {
      c_.skip(12 * 8, "CPose3D");  // x, y, z and a rotation matrix
    } else if (name == "CObservation2DRangeScan" && v >= 6 && v <= 7) {
      c_.skip(4 + 1 + 4, "aperture, direction and maximum range");
      pose3d(depth);
      const uint32_t n = count(kMaxBeams, 5, "beams");
      c_.skip(5ull * n, "ranges and validity");
      c_.skip(4 + 8 + 4, "stdError, timestamp and beam aperture");
      label("sensor label");
      c_.skip(8, "deltaPitch");
      if (v >= 7 && c_.get<uint8_t>("intensity flag")) c_.skip(4ull * n, "intensities");
    } else if (name == "CObservationOdometry" && v <= 2) {
      pose2d(depth);
      label("sensor label");
      c_.skip(8, "timestamp");
      if (v >= 1) {
        const bool encoders = c_.get<uint8_t>("encoder flag");
        if (encoders || v < 2) c_.skip(8, "encoder ticks");
        const bool velocities = c_.get<uint8_t>("velocity flag");
        if (v < 2)
          c_.skip(8, "velocities");
        else if (velocities)
          c_.skip(3 * 8, "velocities");
      }
    } else if (name == "CActionRobotMovement2D" && v >= 4 && v <= 7) {
      const int32_t method = c_.get<int32_t>("estimation method");
      if (method != 0) throw Unknown();  // a stored pose PDF: MRPT reads it
      pose2d(depth);
      const int32_t model = c_.get<int32_t>("motion model");
      if (model != 0 && model != 1)
        throw std::runtime_error("motion model " + std::to_string(model) + " (MRPT knows 0 and 1)");
      c_.skip(6 * 4, "Gaussian model");
      const int32_t particles = c_.get<int32_t>("particle count");
      // MRPT draws this many samples for the Thrun model while it decodes.
      if (model == 1 && (particles < 0 || particles > kMaxMotionParticles))
        throw std::runtime_error("motion model with " + std::to_string(particles) + " particles");
      c_.skip(4 * 4 + (v >= 5 ? 2 * 4 : 0), "Thrun model");
      const bool velocities = c_.get<uint8_t>("velocity flag");
      if (v < 7)
        c_.skip(2 * 4, "velocities");
      else if (velocities)
        c_.skip(3 * 8, "velocities");
      const bool encoders = c_.get<uint8_t>("encoder flag");
      if (v < 7 || encoders) c_.skip(8, "encoder ticks");
      if (v >= 6) c_.skip(8, "timestamp");
    } else {
      throw Unknown();
    }
  }

  Cursor& c_;
};

}  // namespace

RawlogEntryScan scanRawlogEntry(mrpt::io::CStream& in, std::vector<uint8_t>& bytes) {
  Cursor c(in, bytes);
  RawlogEntryScan scan;
  if (c.atEnd()) return scan;
  try {
    EntryCheck(c).object(0);
    scan.result = RawlogEntryScan::Result::Complete;
    scan.size = c.pos();
  } catch (const Unknown&) {
    scan.result = RawlogEntryScan::Result::Unchecked;
    scan.size = bytes.size();
  } catch (const Truncated& e) {
    throw std::runtime_error(std::string("truncated rawlog (the file ends inside this entry): ") +
                             e.what());
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string("corrupt rawlog entry: ") + e.what());
  }
  return scan;
}

}  // namespace io
}  // namespace fuzzy_slam
