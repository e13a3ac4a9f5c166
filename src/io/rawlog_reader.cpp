#include "fuzzy_slam/io/rawlog_reader.h"

#include <mrpt/io/CFileGZInputStream.h>
#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CActionRobotMovement2D.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/obs/CObservationOdometry.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/serialization/CArchive.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "rawlog_entry_check.h"

namespace fuzzy_slam {
namespace io {

using namespace mrpt::obs;

struct RawlogReader::Impl {
  mrpt::io::CFileGZInputStream file;
  std::vector<uint8_t> ahead;  // bytes of the next entries, read by the check
};

namespace {

// What MRPT decodes an entry from: the checked bytes, then, for an entry the
// check does not know to its end, the rest of the file.
class EntryStream : public mrpt::io::CStream {
 public:
  EntryStream(const std::vector<uint8_t>& bytes, uint64_t size, mrpt::io::CStream* rest)
      : bytes_(bytes), size_(size), rest_(rest) {}
  size_t Read(void* buf, size_t n) override {
    // Past the checked bytes everything comes from the file.
    const size_t from_bytes = pos_ < size_ ? std::min<uint64_t>(n, size_ - pos_) : 0;
    if (from_bytes > 0) std::memcpy(buf, bytes_.data() + pos_, from_bytes);
    pos_ += from_bytes;
    if (from_bytes == n || !rest_) return from_bytes;
    const size_t got = rest_->Read(static_cast<uint8_t*>(buf) + from_bytes, n - from_bytes);
    if (got > n - from_bytes) return from_bytes;  // gzread's -1: a corrupt stream
    pos_ += got;
    return from_bytes + got;
  }
  size_t Write(const void*, size_t) override { return 0; }
  uint64_t Seek(int64_t, CStream::TSeekOrigin) override {
    throw std::runtime_error("rawlog entries are read forward only");
  }
  uint64_t getTotalBytesCount() const override { return size_; }
  uint64_t getPosition() const override { return pos_; }

 private:
  const std::vector<uint8_t>& bytes_;
  uint64_t size_;
  mrpt::io::CStream* rest_;
  uint64_t pos_ = 0;
};

Pose2D toPose(const mrpt::poses::CPose2D& p) {
  return Pose2D(p.x(), p.y(), p.phi());
}

// `source` says how the beams were placed; `warning` is set when the
// observation's geometry had to be read other than documented.
Scan toScan(const CObservation2DRangeScan& o, std::string& source, std::string& warning) {
  Scan s;
  s.stamp = mrpt::Clock::toDouble(o.timestamp);
  const size_t n = o.getScanSize();
  s.ranges.resize(n);
  // MRPT spreads `aperture` over n - 1 steps, from -aperture/2 (right) when
  // rightToLeft; a left-to-right scan is stored reversed here.
  for (size_t k = 0; k < n; ++k) {
    const size_t src = o.rightToLeft ? k : n - 1 - k;
    const float r = o.getScanRange(src);
    if (o.getScanRangeValidity(src)) {
      s.ranges[k] = r;
    } else {
      // MRPT marks both "no return" and errors invalid; a value at the
      // maximum is a no-return, anything else is just not usable.
      s.ranges[k] = r >= o.maxRange ? std::numeric_limits<float>::infinity()
                                    : std::numeric_limits<float>::quiet_NaN();
    }
  }
  // The aperture is documented in radians; beyond 2 pi it cannot be, and a
  // writer that put degrees there is read as such (and said, in `warning`).
  double aperture = o.aperture;
  if (std::isfinite(aperture) && aperture > 2.0 * M_PI + 1e-4 && aperture <= 360.0) {
    aperture *= M_PI / 180.0;
    warning = "aperture " + std::to_string(o.aperture) +
              " is more than a full turn in radians: read in degrees";
  }
  s.angle_min = -0.5 * aperture;
  s.angle_increment = n > 1 ? aperture / static_cast<double>(n - 1) : 0.0;
  s.range_min = 0.0;
  s.range_max = o.maxRange;
  // A laser mounted upside down (its z axis pointing down) sees its beams
  // clockwise in the robot's frame; its heading is where its x axis points.
  const auto R = o.sensorPose.getRotationMatrix();
  const bool upside_down = R(2, 2) < 0.0;
  s.sensor_pose = Pose2D(o.sensorPose.x(), o.sensorPose.y(), std::atan2(R(1, 0), R(0, 0)));
  if (upside_down) s = mirrored(s);
  char what[320];
  std::snprintf(what, sizeof(what),
                "CObservation2DRangeScan: aperture %.6g rad over %zu beams (both ends), %s%s, "
                "maxRange %.4g m, sensor at (%.3g m, %.3g m, %.3g deg)",
                aperture, n, o.rightToLeft ? "right to left" : "left to right (reversed)",
                upside_down ? ", upside down (mirrored)" : "", o.maxRange, s.sensor_pose.x,
                s.sensor_pose.y, s.sensor_pose.theta * 180.0 / M_PI);
  source = what;
  return s;
}

}  // namespace

RawlogReader::RawlogReader(const std::string& path) : LogReader(path), impl_(new Impl) {
  if (!impl_->file.open(path)) throw std::runtime_error(path + ": cannot open");
  // Peek until the first odometry (or a few scans) so hasOdometry() is
  // known before the run.
  while (!has_odometry_ && pending_.size() < 8 && readEntry()) {
  }
  if (saw_action_) {
    // Actions/observations layout: odometry is the sum of the increments, so
    // scans before the first increment are at its origin.
    for (LogRecord& r : pending_)
      if (!r.odom) r.odom = Pose2D();
  }
}

RawlogReader::~RawlogReader() = default;

bool RawlogReader::readEntry() {
  // Objects are read one by one here rather than with CRawlog's pair
  // helpers: those print and swallow a decoding error as if it were the end
  // of the file, and a corrupt log must stop the run with its position.
  const std::string where = path() + ":entry " + std::to_string(entry_ + 1) + ": ";
  RawlogEntryScan scan;
  try {
    scan = scanRawlogEntry(impl_->file, impl_->ahead);
  } catch (const std::exception& e) {
    throw std::runtime_error(where + e.what());
  }
  if (scan.result == RawlogEntryScan::Result::End) return false;
  const bool checked = scan.result == RawlogEntryScan::Result::Complete;
  EntryStream stream(impl_->ahead, scan.size, checked ? nullptr : &impl_->file);
  auto archive = mrpt::serialization::archiveFrom(stream);
  mrpt::serialization::CSerializable::Ptr object;
  try {
    archive >> object;
  } catch (const std::exception& e) {
    // MRPT reports any failure inside an object as an end of file; it is
    // one only when the file is at its end.
    if (!checked && impl_->file.checkEOF())
      throw std::runtime_error(where + "truncated rawlog (the file ends inside this entry)");
    // MRPT's message is long (a stack trace); its first line says what.
    std::string what = e.what();
    what = what.substr(0, what.find('\n'));
    throw std::runtime_error(where + "corrupt rawlog entry: " + what);
  }
  if (checked) {
    if (stream.getPosition() != scan.size)
      throw std::runtime_error(where + "corrupt rawlog entry: MRPT decoded " +
                               std::to_string(stream.getPosition()) + " of its " +
                               std::to_string(scan.size) + " bytes");
    impl_->ahead.erase(impl_->ahead.begin(), impl_->ahead.begin() + scan.size);
  } else {
    impl_->ahead.clear();
  }
  ++entry_;

  auto addObservation = [&](const CObservation::Ptr& o) {
    if (auto odo = std::dynamic_pointer_cast<CObservationOdometry>(o)) {
      odom_ = toPose(odo->odometry);
      has_odometry_ = true;
    } else if (auto scan = std::dynamic_pointer_cast<CObservation2DRangeScan>(o)) {
      LogRecord r;
      std::string source, warning;
      r.scan = toScan(*scan, source, warning);
      if (geometry_source_.empty()) geometry_source_ = source;
      if (!warning.empty()) warn(entry_, warning);
      r.odom = odom_;
      r.line = entry_;
      pending_.push_back(std::move(r));
    }
  };
  if (auto actions = std::dynamic_pointer_cast<CActionCollection>(object)) {
    for (size_t i = 0; i < actions->size(); ++i) {
      auto move = std::dynamic_pointer_cast<CActionRobotMovement2D>(actions->get(i));
      if (!move || !move->poseChange) continue;
      // Odometry increments: accumulate from the origin of the log.
      const Pose2D delta = toPose(move->poseChange->getMeanVal());
      odom_ = odom_ ? odom_->compose(delta) : delta;
      saw_action_ = true;
      has_odometry_ = true;
      break;  // one movement per action collection
    }
  } else if (auto frame = std::dynamic_pointer_cast<CSensoryFrame>(object)) {
    for (size_t i = 0; i < frame->size(); ++i) addObservation(frame->getObservationByIndex(i));
  } else if (auto obs = std::dynamic_pointer_cast<CObservation>(object)) {
    addObservation(obs);
  }
  // Other objects (maps, comments) carry nothing for the mapper.
  return true;
}

bool RawlogReader::read(LogRecord& record) {
  while (pending_.empty()) {
    if (!readEntry()) return false;
  }
  record = std::move(pending_.front());
  pending_.pop_front();
  return true;
}

}  // namespace io
}  // namespace fuzzy_slam
