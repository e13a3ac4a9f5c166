// What drawing a loop correction's stale parts in squares costs against drawing
// them at once (Mapper::drawStalePart vs drawStale), on a log with loop closure:
// after every scan that leaves parts stale they are drawn whole, at once (side
// 0) or square by square; at the end a refresh (markRefresh, what dynamic_map
// and save_map draw) likewise. Prints the CPU seconds in all, the largest single
// call (what holds the nodelet's mapper lock) and a hash of the final map (the
// same for every side: the parts end as the drawing at once).
//
//   bench_draw_parts LOG SIDE_IN_TILES [SIDE_IN_TILES ...]
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>

#include "fuzzy_slam/io/log_defaults.h"
#include "fuzzy_slam/io/log_reader.h"
#include "fuzzy_slam/io/sensor_setup.h"
#include "fuzzy_slam/mapper.h"

using namespace fuzzy_slam;

namespace {
double threadCpu() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// Draws what is stale (side 0: at once); adds the CPU time, keeps the largest call.
struct Drawing {
  double total = 0.0, largest = 0.0;
  size_t calls = 0;
  void run(Mapper& m, int side) {
    for (bool more = true; more;) {
      const double t0 = threadCpu();
      more = side == 0 ? (m.drawStale(), false) : m.drawStalePart(side);
      const double d = threadCpu() - t0;
      total += d, largest = std::max(largest, d);
      calls += side == 0 || more;
    }
  }
};

void runLog(const char* log, int side) {
  auto reader = io::openLog(log);
  io::SensorProbe probe = io::readSensorProbe(*reader, 0);
  const io::SensorSetup setup = io::setUpSensor(
      probe.scans, {{"mapper/motion_model", io::defaultMotionModel(reader->hasOdometry())},
                    {"loop_closure/enabled", "true"},
                    {"mapper/seed", "1"}});
  SensorInputFilter filter = setup.filter();
  Mapper m(setup.options);
  Drawing live, refresh;
  auto feed = [&](io::LogRecord& r) {
    if (!r.rejected.empty()) return;
    filter.apply(r.scan);
    m.addScan(r.scan, r.odom);
    if (m.submapGraph().stale()) live.run(m, side);
  };
  for (io::LogRecord& r : probe.head) feed(r);
  io::LogRecord r;
  while (reader->next(r)) feed(r);
  m.markRefresh();
  refresh.run(m, side);
  uint64_t h = 1469598103934665603ULL;  // FNV-1a over the combined layer's bits
  int x0, y0, x1, y1;
  if (m.map().bounds(x0, y0, x1, y1))
    for (int iy = y0; iy <= y1; ++iy)
      for (int ix = x0; ix <= x1; ++ix) {
        const float v = m.map().combined(ix, iy);
        uint32_t b;
        std::memcpy(&b, &v, sizeof(b));
        h = (h ^ b) * 1099511628211ULL;
      }
  std::printf(
      "%s side %d tiles: live %zu calls, %.3f s CPU, largest %.1f ms; refresh %zu calls, %.3f s "
      "CPU, largest %.1f ms; map hash %016llx\n",
      log, side, live.calls, live.total, live.largest * 1e3, refresh.calls, refresh.total,
      refresh.largest * 1e3, static_cast<unsigned long long>(h));
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s LOG SIDE_IN_TILES [SIDE_IN_TILES ...] (0: at once)\n", argv[0]);
    return 2;
  }
  for (int k = 2; k < argc; ++k) runLog(argv[1], std::atoi(argv[k]));
  return 0;
}
