#include "fuzzy_slam/io/log_reader.h"

#include <zlib.h>

#include <cctype>
#include <stdexcept>

#include "fuzzy_slam/io/carmen_reader.h"
#include "fuzzy_slam/io/rawlog_reader.h"
#include "fuzzy_slam/io/rosbag_reader.h"
#include "fuzzy_slam/io/urg_dat_reader.h"
#include "fuzzy_slam/scan_checks.h"
#include "text_tokens.h"

namespace fuzzy_slam {
namespace io {

std::string LogReader::where(size_t line, const std::string& what) const {
  return path_ + ":" + std::to_string(line) + ": " + what;
}

void LogReader::warn(size_t line, const std::string& what) {
  if (warned_.insert(what).second) warnings_.push_back(where(line, what));
}

bool LogReader::next(LogRecord& record) {
  record.rejected.clear();
  if (!read(record)) return false;
  if (record.rejected.empty()) {
    record.rejected = scanGeometryError(record.scan);
    if (record.rejected.empty() && record.scan.angle_increment < 0.0)
      record.scan = reversed(record.scan);
  }
  return true;
}

namespace {

bool endsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// The first bytes of the file, decompressed when it is gzip.
std::string head(const std::string& path, size_t bytes) {
  gzFile f = gzopen(path.c_str(), "rb");
  if (!f) throw std::runtime_error(path + ": cannot open");
  std::string buf(bytes, '\0');
  const int n = gzread(f, &buf[0], static_cast<unsigned>(bytes));
  gzclose(f);
  buf.resize(n > 0 ? static_cast<size_t>(n) : 0);
  return buf;
}

bool looksLikeCarmen(const std::string& text) {
  size_t pos = 0;
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    const std::string line = text.substr(pos, end - pos);
    for (const char* kw : {"FLASER ", "ROBOTLASER1 ", "ODOM ", "PARAM ", "RLASER ", "RAWLASER"}) {
      if (line.rfind(kw, 0) == 0) return true;
    }
    pos = end + 1;
  }
  return false;
}

bool looksLikeUrgDat(const std::string& text) {
  const std::string first = text.substr(0, text.find('\n'));
  const auto tok = splitWhitespace(first);
  if (tok.size() < static_cast<size_t>(UrgDatReader::kFirstRangeToken + UrgDatReader::kBeams))
    return false;
  double v;
  for (const auto& t : tok)
    if (!parseNumber(t, v)) return false;
  return true;
}

}  // namespace

std::string detectLogFormat(const std::string& path) {
  // A bag's header is plain text even though the rest is binary.
  const std::string text = head(path, 16384);
  if (text.rfind("#ROSBAG V2.0", 0) == 0 || endsWith(path, ".bag")) return "rosbag";
  if (endsWith(path, ".rawlog") || endsWith(path, ".rawlog.gz")) return "rawlog";
  if (looksLikeCarmen(text)) return "carmen";
  if (looksLikeUrgDat(text)) return "urg_dat";
  throw std::runtime_error(path +
                           ": unknown log format (expected a CARMEN log, a URG-04LX .dat log, "
                           "an MRPT .rawlog or a ROS .bag; set the format explicitly otherwise)");
}

std::unique_ptr<LogReader> openLog(const std::string& path, const LogReaderOptions& options) {
  const std::string format = options.format == "auto" ? detectLogFormat(path) : options.format;
  if (format == "carmen") return std::make_unique<CarmenReader>(path);
  if (format == "urg_dat") return std::make_unique<UrgDatReader>(path);
  if (format == "rawlog") return std::make_unique<RawlogReader>(path);
  if (format == "rosbag") return std::make_unique<RosbagReader>(path, options);
  throw std::runtime_error("unknown log format '" + format +
                           "' (known: auto, carmen, urg_dat, rawlog, rosbag)");
}

}  // namespace io
}  // namespace fuzzy_slam
