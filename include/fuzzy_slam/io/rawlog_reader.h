// RawlogReader: MRPT rawlogs (plain or gzip) through mrpt-obs, in both
// layouts: actions/observations (CActionCollection + CSensoryFrame; odometry
// accumulated from CActionRobotMovement2D increments) and observations only
// (CObservation2DRangeScan + CObservationOdometry, whose absolute odometry
// is attached to the scans that follow it).
#pragma once

#include <deque>
#include <memory>
#include <optional>
#include <string>

#include "fuzzy_slam/io/log_reader.h"

namespace fuzzy_slam {
namespace io {

class RawlogReader : public LogReader {
 public:
  explicit RawlogReader(const std::string& path);
  ~RawlogReader() override;
  std::string format() const override { return "rawlog"; }
  // True once odometry was seen; the constructor peeks at the first entries.
  bool hasOdometry() const override { return has_odometry_; }

 protected:
  bool read(LogRecord& record) override;

 private:
  bool readEntry();  // decodes one rawlog entry into pending_

  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::deque<LogRecord> pending_;
  std::optional<Pose2D> odom_;
  bool has_odometry_ = false;
  bool saw_action_ = false;
  size_t entry_ = 0;
};

}  // namespace io
}  // namespace fuzzy_slam
