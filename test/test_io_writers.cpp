// Result writers (map_server PGM/YAML read back, layer PNGs, TUM, summary
// JSON) and the mapper parameter table.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "fuzzy_slam/io/layer_images.h"
#include "fuzzy_slam/io/map_server_files.h"
#include "fuzzy_slam/io/mapper_params.h"
#include "fuzzy_slam/io/occupancy_raster.h"
#include "fuzzy_slam/io/run_summary.h"
#include "fuzzy_slam/io/tum_trajectory.h"
#include "fuzzy_slam/local_map_builder.h"
#include "io_test_support.h"

using namespace fuzzy_slam;
using namespace fuzzy_slam::io;
using fuzzy_slam::test::ScratchDir;

namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A semicircular wall of radius 2 m in front of a sensor at the origin.
FuzzyGrid arcGrid() {
  Scan s;
  s.angle_min = -M_PI / 2;
  s.angle_increment = M_PI / 180;
  s.range_min = 0.1;
  s.range_max = 80;
  s.ranges.assign(180, 2.0f);
  const ConfidenceModel model(sensorProfile("sick_lms"));
  LocalMapOptions lo;
  lo.resolution = 0.05;
  const LocalMapBuilder builder(model, lo);
  FuzzyGrid grid(0.05, 0.3);
  grid.integrate(builder.build(s, Pose2D()));
  return grid;
}

}  // namespace

TEST(MapServerFiles, RoundTripOfAHandMadeRaster) {
  ScratchDir dir;
  OccupancyRaster r;
  r.width = 7;
  r.height = 4;
  r.resolution = 0.1;
  r.origin_x = -1.25;
  r.origin_y = 3.5;
  for (int i = 0; i < r.width * r.height; ++i)
    r.data.push_back(i % 3 == 0 ? 100 : i % 3 == 1 ? 0 : -1);
  const std::string yaml = dir.file("m.yaml");
  writeMapServer(yaml, r);
  const std::string text = slurp(yaml);
  EXPECT_NE(text.find("image: m.pgm"), std::string::npos) << text;
  EXPECT_NE(text.find("occupied_thresh: 0.65"), std::string::npos) << text;
  EXPECT_NE(text.find("free_thresh: 0.196"), std::string::npos) << text;
  EXPECT_NE(text.find("negate: 0"), std::string::npos) << text;

  // The PGM's first pixel row is the top of the map (highest y): cell (0, 3).
  const std::string pgm = slurp(dir.file("m.pgm"));
  const size_t header = pgm.size() - 7 * 4;
  EXPECT_EQ(static_cast<unsigned char>(pgm[header]), r.at(0, 3) == 100 ? 0
                                                     : r.at(0, 3) == 0 ? 254
                                                                       : 205);
  EXPECT_EQ(static_cast<unsigned char>(pgm[pgm.size() - 7]), 0);  // cell (0, 0) = 100 -> black

  const OccupancyRaster back = readMapServer(yaml);
  EXPECT_EQ(back.width, r.width);
  EXPECT_EQ(back.height, r.height);
  EXPECT_DOUBLE_EQ(back.resolution, r.resolution);
  EXPECT_DOUBLE_EQ(back.origin_x, r.origin_x);
  EXPECT_DOUBLE_EQ(back.origin_y, r.origin_y);
  EXPECT_EQ(back.data, r.data);
}

TEST(MapServerFiles, FuzzyGridRoundTrip) {
  ScratchDir dir;
  const FuzzyGrid grid = arcGrid();
  const OccupancyRaster r = occupancyFrom(grid, OccupancyRule());
  ASSERT_GT(r.width, 0);
  auto cellAt = [&](const OccupancyRaster& m, double x, double y) -> int {
    const int cx = static_cast<int>(std::floor((x - m.origin_x) / m.resolution));
    const int cy = static_cast<int>(std::floor((y - m.origin_y) / m.resolution));
    if (cx < 0 || cy < 0 || cx >= m.width || cy >= m.height) return -100;  // outside
    return m.at(cx, cy);
  };
  EXPECT_EQ(cellAt(r, 2.01, 0.01), 100);  // the wall
  EXPECT_EQ(cellAt(r, 1.0, 0.01), 0);     // seen through
  EXPECT_EQ(cellAt(r, 0.01, 1.01), 0);
  EXPECT_EQ(cellAt(r, 1.9, 1.9), -1);      // beyond the wall: never seen
  EXPECT_EQ(cellAt(r, -1.0, 0.01), -100);  // behind the sensor: outside the map
  // The origin is the corner of the lowest cell, so cells keep their place.
  EXPECT_NEAR(r.origin_x / r.resolution, std::round(r.origin_x / r.resolution), 1e-9);
  writeMapServer(dir.file("map.yaml"), r);
  const OccupancyRaster back = readMapServer(dir.file("map.yaml"));
  EXPECT_EQ(back.data, r.data);
  EXPECT_NEAR(back.origin_x, r.origin_x, 1e-6);
  EXPECT_NEAR(back.origin_y, r.origin_y, 1e-6);
}

TEST(MapServerFiles, CoarseRasterKeepsEveryWallAndFitsTheBound) {
  const FuzzyGrid grid = arcGrid();
  const OccupancyRaster fine = occupancyFrom(grid, OccupancyRule());
  const size_t cells = static_cast<size_t>(fine.width) * fine.height;
  EXPECT_EQ(occupancyStep(grid, 0), 1);
  EXPECT_EQ(occupancyStep(grid, cells), 1);
  const int step = occupancyStep(grid, cells / 5);
  EXPECT_GE(step, 3);
  const OccupancyRaster coarse = occupancyFrom(grid, OccupancyRule(), step);
  EXPECT_LE(static_cast<size_t>(coarse.width) * coarse.height, cells / 5);
  EXPECT_DOUBLE_EQ(coarse.resolution, fine.resolution * step);
  EXPECT_DOUBLE_EQ(coarse.origin_x, fine.origin_x);
  EXPECT_DOUBLE_EQ(coarse.origin_y, fine.origin_y);
  // Each coarse cell: occupied if any of its fine cells is, else free if any
  // is, else unknown.
  for (int cy = 0; cy < coarse.height; ++cy)
    for (int cx = 0; cx < coarse.width; ++cx) {
      int want = -1;
      for (int y = cy * step; y < std::min(fine.height, (cy + 1) * step); ++y)
        for (int x = cx * step; x < std::min(fine.width, (cx + 1) * step); ++x) {
          const int v = fine.at(x, y);
          if (v == 100 || (v == 0 && want == -1)) want = v;
        }
      ASSERT_EQ(coarse.at(cx, cy), want) << cx << "," << cy;
    }
}

TEST(MapServerFiles, UnwritablePathNamesTheFile) {
  OccupancyRaster r;
  r.width = r.height = 1;
  r.data = {0};
  try {
    writeMapServer("/nonexistent_dir/map.yaml", r);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent_dir/map.pgm"), std::string::npos)
        << e.what();
  }
}

TEST(LayerImages, EightBitWithYUp) {
  ScratchDir dir;
  const FuzzyGrid grid = arcGrid();
  const DenseLayer occ = grid.cropAll(Layer::Occupied);
  writeLayerPng(dir.file("occ.png"), grid, Layer::Occupied);
  writeLayerPng(dir.file("space.png"), grid, Layer::Space);
  const cv::Mat img = cv::imread(dir.file("occ.png"), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.type(), CV_8UC1);
  EXPECT_EQ(img.cols, occ.width);
  EXPECT_EQ(img.rows, occ.height);
  // The wall's top point (0, 2) is near the image top; its bottom (0, -2) near the bottom.
  const int cx = static_cast<int>(std::floor(0.01 / occ.resolution)) - occ.ix0;
  const int top_row =
      occ.height - 1 - (static_cast<int>(std::floor(2.01 / occ.resolution)) - occ.iy0);
  const int bottom_row =
      occ.height - 1 - (static_cast<int>(std::floor(-1.99 / occ.resolution)) - occ.iy0);
  EXPECT_LT(top_row, img.rows / 4);
  EXPECT_GT(bottom_row, 3 * img.rows / 4);
  EXPECT_GT(img.at<unsigned char>(top_row, cx), 128);
  EXPECT_GT(img.at<unsigned char>(bottom_row, cx), 128);
  EXPECT_EQ(img.at<unsigned char>(img.rows / 2, cx + 10), 0);  // free inside: no obstacle
  EXPECT_THROW(writeLayerPng("/nonexistent_dir/x.png", grid, Layer::Combined), std::runtime_error);
}

TEST(TumTrajectory, RoundTrip) {
  ScratchDir dir;
  std::vector<StampedPose2D> poses = {{1.5, Pose2D(1, 2, 0.5)}, {2.25, Pose2D(-3, 4, -3.0)}};
  writeTum(dir.file("t.tum"), poses);
  const auto back = readTum(dir.file("t.tum"));
  ASSERT_EQ(back.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_NEAR(back[i].stamp, poses[i].stamp, 1e-6);
    EXPECT_NEAR(back[i].pose.x, poses[i].pose.x, 1e-6);
    EXPECT_NEAR(back[i].pose.y, poses[i].pose.y, 1e-6);
    EXPECT_NEAR(normalizeAngleDiff(back[i].pose.theta - poses[i].pose.theta), 0.0, 1e-8);
  }
  EXPECT_NE(slurp(dir.file("t.tum")).find("1.500000 1.000000 2.000000 0 0 0 "), std::string::npos);
  const std::string bad = dir.write("bad.tum", "1 2 3 4 5 6 7 8\n1 2 3\n");
  try {
    readTum(bad);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(bad + ":2:"), std::string::npos);
  }
}

TEST(RunSummary, JsonAndPercentiles) {
  EXPECT_DOUBLE_EQ(percentile({}, 50), 0.0);
  std::vector<double> v;
  for (int i = 100; i >= 1; --i) v.push_back(i);
  EXPECT_DOUBLE_EQ(percentile(v, 50), 50.0);
  EXPECT_DOUBLE_EQ(percentile(v, 95), 95.0);
  EXPECT_DOUBLE_EQ(percentile(v, 100), 100.0);
  ScratchDir dir;
  RunSummary s;
  s.input = "a \"quoted\" path";
  s.scans_read = 12;
  s.ms_per_scan_p95 = 1.5;
  s.ms_per_scan_max = 40.25;
  s.slowest_scan = 7;
  writeSummaryJson(dir.file("s.json"), s);
  const std::string j = slurp(dir.file("s.json"));
  EXPECT_NE(j.find("\"scans_read\": 12,"), std::string::npos) << j;
  EXPECT_NE(j.find("\"ms_per_scan_p95\": 1.5,"), std::string::npos) << j;
  EXPECT_NE(j.find("\"ms_per_scan_max\": 40.25,"), std::string::npos) << j;
  EXPECT_NE(j.find("\"slowest_scan\": 7,"), std::string::npos) << j;
  EXPECT_NE(j.find("a \\\"quoted\\\" path"), std::string::npos) << j;
}

TEST(MapperParams, EveryParameterRoundTripsItsDefault) {
  MapperOptions o;
  for (const auto& p : mapperParameters()) {
    SCOPED_TRACE(p.name);
    const std::string v = paramText(p, o);
    EXPECT_NO_THROW(applyParam(o, p.name, v));
    EXPECT_EQ(paramText(p, o), v);
  }
  EXPECT_NO_THROW(validate(o));
  const std::string md = mapperParamsMarkdown();
  for (const auto& p : mapperParameters())
    EXPECT_NE(md.find("| `" + p.name + "` | " + p.unit + " | " + paramText(p, MapperOptions())),
              std::string::npos);
  EXPECT_NE(md.find("| `registration/window_xy` | m | 0.15 | (0, inf) | "), std::string::npos);
  EXPECT_NE(md.find("| `cuckoo/nests` |  | 15 | integer [2, inf) | "), std::string::npos);
  EXPECT_NE(md.find("| `mapper/motion_model` |  | odometry | odometry, cmd_vel, "
                    "constant_velocity, none | "),
            std::string::npos);
}

// Text just outside a parameter's range is refused when parsed, with the
// parameter's group/name, range and unit; text at a closed bound is taken.
TEST(MapperParams, TextOutsideEveryRangeIsRefusedByName) {
  auto text = [](double v) {
    char buf[40];
    std::snprintf(buf, sizeof(buf), "%.17g", v);
    return std::string(buf);
  };
  size_t refused = 0;
  for (const auto& p : mapperParameters()) {
    if (p.kind != ParameterKind::Real && p.kind != ParameterKind::Integer &&
        p.kind != ParameterKind::RealList)
      continue;
    SCOPED_TRACE(p.name);
    const double step = p.kind == ParameterKind::Integer ? 1.0 : 1e-6;
    struct End {
      double bound;
      bool open;
      double outward;
    };
    for (const End e :
         {End{p.range.min, p.range.min_open, -step}, End{p.range.max, p.range.max_open, step}}) {
      if (std::isinf(e.bound)) continue;
      MapperOptions o;
      if (!e.open) {
        EXPECT_NO_THROW(applyParam(o, p.name, text(e.bound)));
      }
      const std::string outside = text(e.open ? e.bound : e.bound + e.outward);
      try {
        applyParam(o, p.name, outside);
        ADD_FAILURE() << outside << " accepted";
      } catch (const std::invalid_argument& err) {
        const std::string m = err.what();
        EXPECT_EQ(m.rfind("parameter '" + p.name + "': ", 0), 0u) << m;
        EXPECT_NE(m.find("out of range " + p.range.text() + (p.unit.empty() ? "" : " " + p.unit)),
                  std::string::npos)
            << m;
        ++refused;
      }
    }
  }
  EXPECT_GT(refused, 60u);
  // Unsigned fields refuse a negative value, and integers what their type cannot hold.
  MapperOptions o;
  EXPECT_THROW(applyParam(o, "mapper/seed", "-1"), std::invalid_argument);
  EXPECT_THROW(applyParam(o, "mapper/max_consecutive_failures", "-1"), std::invalid_argument);
  EXPECT_THROW(applyParam(o, "cuckoo/nests", "99999999999"), std::invalid_argument);
  EXPECT_EQ(o.seed, MapperOptions().seed);
}

TEST(MapperParams, OneSpellingPerMotionModel) {
  MapperOptions o;
  applyParam(o, "mapper/motion_model", "cmd_vel");
  EXPECT_EQ(o.motion_model, MotionModel::CmdVel);
  EXPECT_EQ(toString(MotionModel::CmdVel), "cmd_vel");
  for (const auto& name : motionModelNames()) {
    applyParam(o, "mapper/motion_model", name);
    EXPECT_EQ(toString(o.motion_model), name);
  }
  try {
    applyParam(o, "mapper/motion_model", "commanded_velocity");
    ADD_FAILURE() << "commanded_velocity accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "parameter 'mapper/motion_model': 'commanded_velocity' is not one of odometry, "
                 "cmd_vel, constant_velocity, none");
  }
}

TEST(MapperParams, SetsFieldsAndRejectsBadInput) {
  MapperOptions o;
  applyParams(o, {{"registration/window_xy", "0.3"},
                  {"cuckoo/max_evaluations", "800"},
                  {"mapper/motion_model", "none"},
                  {"mapper/reference", "previous_scan"},
                  {"sensor/k_table_range", "0.1, 8, 20"},
                  {"sensor/k_table_value", "[0.9,0.8,0.5]"}});
  EXPECT_DOUBLE_EQ(o.registration.window_xy, 0.3);
  EXPECT_EQ(o.registration.cuckoo.max_evaluations, 800);
  EXPECT_EQ(o.motion_model, MotionModel::None);
  EXPECT_EQ(o.reference, RegistrationReferenceKind::PreviousScan);
  EXPECT_EQ(o.sensor.k_table_value, (std::vector<double>{0.9, 0.8, 0.5}));

  auto message = [](std::vector<std::pair<std::string, std::string>> p) {
    MapperOptions m;
    try {
      applyParams(m, p);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message({{"registration/windw_xy", "1"}}).find("registration/windw_xy"),
            std::string::npos);
  EXPECT_NE(message({{"registration/window_xy", "abc"}}).find("registration/window_xy"),
            std::string::npos);
  EXPECT_NE(message({{"cuckoo/nests", "2.5"}}).find("cuckoo/nests"), std::string::npos);
  EXPECT_NE(message({{"cuckoo/nests", "1"}}).find("cuckoo/nests"), std::string::npos);
  EXPECT_NE(message({{"mapper/motion_model", "teleport"}}).find("teleport"), std::string::npos);
  EXPECT_NE(message({{"sensor/profile", "lidar9000"}}).find("lidar9000"), std::string::npos);
  EXPECT_EQ(message({{"mapper/unknown_level", "1.5"}}),
            "parameter 'mapper/unknown_level': 1.5 is out of range (0, 1)");
  EXPECT_NE(message({{"registration/window_xy", "nan"}}).find("registration/window_xy"),
            std::string::npos);
  // What relates two parameters is checked once all are set, whatever the order.
  EXPECT_EQ(message({{"cuckoo/max_evaluations", "10"}, {"cuckoo/nests", "8"}}), "");
  EXPECT_NE(message({{"cuckoo/max_evaluations", "10"}}).find("cuckoo/nests"), std::string::npos);
}

TEST(MapperParams, ProfileFirstWhateverTheOrder) {
  MapperOptions o;
  applyParams(o, {{"sensor/range_max", "12"}, {"sensor/profile", "sick_lms"}});
  EXPECT_EQ(o.sensor.name, "sick_lms");
  EXPECT_DOUBLE_EQ(o.sensor.range_max, 12.0);  // the override survives the profile
  EXPECT_DOUBLE_EQ(o.sensor.delta_theta, sensorProfile("sick_lms").delta_theta);
  EXPECT_EQ(splitAssignment("a/b=c=d"), (std::pair<std::string, std::string>{"a/b", "c=d"}));
  EXPECT_THROW(splitAssignment("novalue"), std::invalid_argument);
}
