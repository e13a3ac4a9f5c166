// The mapper's state file (io/state_mapper.h): a run saved halfway, loaded
// into a fresh mapper and continued gives the uninterrupted run's trajectory
// and map exactly (with loop closure and without: the map drawn again from the
// kept scans is the saved one); a file that is truncated, corrupt, older,
// newer or whose sections disagree is refused with a message, and nothing is
// loaded.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>

#include "fuzzy_slam/io/state_file.h"
#include "fuzzy_slam/io/state_mapper.h"
#include "fuzzy_slam/mapper.h"
#include "io_test_support.h"
#include "synthetic_world.h"

using namespace fuzzy_slam;
using fuzzy_slam::io::StateSection;
using namespace fuzzy_slam::testing;
using fuzzy_slam::test::readBytes;
using fuzzy_slam::test::ScratchDir;
using fuzzy_slam::test::writeBytes;

namespace {

// Two laps of the office, with odometry that drifts (loops to close).
struct Drive {
  std::vector<Scan> scans;
  std::vector<Pose2D> odom, truth;
};
// `millimetres`: ranges in whole millimetres, as logs have them (the kept
// scans give them back exactly); otherwise as the simulation makes them.
Drive officeDrive(int laps, bool millimetres = true) {
  const std::vector<Pose2D> route = officeLaps(laps);
  const World w = officeWorld();
  Drive d;
  Pose2D odom;
  for (size_t k = 0; k < route.size(); ++k) {
    if (k > 0) odom = odom.compose(route[k - 1].between(route[k]).compose(Pose2D(0.003, 0, 0.003)));
    const Scan scan = makeScan(w, route[k], LaserSpec(), 0.005, static_cast<uint32_t>(k), 0.1 * k);
    d.scans.push_back(millimetres ? inMillimetres(scan) : scan);
    d.odom.push_back(odom);
    d.truth.push_back(route[k]);
  }
  return d;
}

// The scan-to-map mapper alone (loop closure off), seed 5.
MapperOptions scanToMapOptions() {
  MapperOptions o;
  o.loop_closure.enabled = false;
  o.seed = 5;
  return o;
}

MapperOptions loopOptions() {
  MapperOptions o;
  o.loop_closure.enabled = true;
  o.loop_closure.submap_distance = 1.0;
  o.loop_closure.min_path_separation = 3.0;
  o.seed = 11;
  return o;
}

void feed(Mapper& m, const Drive& d, size_t from, size_t to) {
  for (size_t k = from; k < to; ++k) m.addScan(d.scans[k], d.odom[k]);
}

void expectSamePose(const Pose2D& a, const Pose2D& b, const std::string& what) {
  EXPECT_EQ(a.x, b.x) << what;
  EXPECT_EQ(a.y, b.y) << what;
  EXPECT_EQ(a.theta, b.theta) << what;
}

// Every cell of every tile, every field.
void expectSameMap(const FuzzyGrid& a, const FuzzyGrid& b) {
  ASSERT_EQ(a.tileCount(), b.tileCount());
  size_t differ = 0;
  a.forEachTile([&](int tx, int ty) {
    for (int k = 0; k < FuzzyGrid::kTileSize * FuzzyGrid::kTileSize; ++k) {
      const int ix = tx * FuzzyGrid::kTileSize + k % FuzzyGrid::kTileSize;
      const int iy = ty * FuzzyGrid::kTileSize + k / FuzzyGrid::kTileSize;
      const auto ca = a.cell(ix, iy), cb = b.cell(ix, iy);
      if (!cb || ca->occ_peak != cb->occ_peak || ca->space_peak != cb->space_peak ||
          ca->occ_evidence != cb->occ_evidence || ca->space_evidence != cb->space_evidence ||
          ca->occ_count != cb->occ_count || ca->occ_mean != cb->occ_mean ||
          ca->hit_w != cb->hit_w || ca->hit_x != cb->hit_x || ca->hit_y != cb->hit_y ||
          ca->hits != cb->hits || ca->passes != cb->passes)
        ++differ;
    }
  });
  EXPECT_EQ(differ, 0u) << "cells differ";
}

void expectSameRun(const Mapper& a, const Mapper& b) {
  ASSERT_EQ(a.trajectory().size(), b.trajectory().size());
  for (size_t i = 0; i < a.trajectory().size(); ++i) {
    expectSamePose(a.trajectory()[i].base_pose, b.trajectory()[i].base_pose,
                   "entry " + std::to_string(i));
    EXPECT_EQ(a.trajectory()[i].score, b.trajectory()[i].score) << i;
  }
  expectSameMap(a.map(), b.map());
  EXPECT_EQ(a.scansIntegrated(), b.scansIntegrated());
  EXPECT_EQ(a.registrationFailures(), b.registrationFailures());
  const SubmapGraph &ga = a.submapGraph(), &gb = b.submapGraph();
  EXPECT_EQ(ga.submaps().size(), gb.submaps().size());
  EXPECT_EQ(ga.poseGraph().edges().size(), gb.poseGraph().edges().size());
  EXPECT_EQ(ga.loopCandidates().size(), gb.loopCandidates().size());
  EXPECT_EQ(ga.optimizations(), gb.optimizations());
  EXPECT_EQ(a.quality().total().registrations, b.quality().total().registrations);
}

std::string loadRefusal(const std::string& path) {
  try {
    io::loadMapperState(path);
  } catch (const io::StateFileError& e) {
    return e.what();
  }
  return "";
}

// A run fed the first half of a drive and saved (which settles it as the
// loaded one will be), and a fresh mapper loaded from the file.
struct SavedHalfway {
  SavedHalfway(const MapperOptions& o, const Drive& d)
      : half(d.scans.size() / 2), path(dir.file("half.fzs")), whole(o) {
    feed(whole, d, 0, half);
    io::saveMapperState(path, whole);
    resumed = io::loadMapperState(path);
  }
  ScratchDir dir;
  size_t half;
  std::string path;
  Mapper whole;
  std::unique_ptr<Mapper> resumed;
};

}  // namespace

TEST(StateMapper, SavedHalfwayAndContinuedIsTheUninterruptedRun) {
  const Drive d = officeDrive(2);
  SavedHalfway s(loopOptions(), d);
  Mapper& whole = s.whole;
  std::unique_ptr<Mapper>& resumed = s.resumed;
  const size_t half = s.half;
  ASSERT_GT(whole.submapGraph().submaps().size(), 3u);
  expectSameRun(whole, *resumed);  // what was saved comes back
  feed(whole, d, half, d.scans.size());
  feed(*resumed, d, half, d.scans.size());
  whole.finish();
  resumed->finish();
  EXPECT_GT(whole.submapGraph().poseGraph().loopEdgeCount(), 0u) << "the second lap closes loops";
  expectSameRun(whole, *resumed);
  // And it maps: the last pose where the drive ended (the map frame is the
  // first scan's pose).
  const Pose2D end = *resumed->lastPose(), truth = d.truth.front().between(d.truth.back());
  EXPECT_LT(std::hypot(end.x - truth.x, end.y - truth.y), 0.1);
}

TEST(StateMapper, AStateTakenWithoutSettlingLoadsAsASettledOne) {
  // The sections do not hold the map (a load draws it whole from the kept
  // scans): taken without settle(), also with parts of the live map stale
  // after a loop correction, they load into the mapper a settled save gives,
  // which goes on alike.
  const Drive d = officeDrive(2);
  ScratchDir dir;
  for (const bool loops : {true, false}) {
    Mapper m(loops ? loopOptions() : scanToMapOptions());
    const size_t at = d.scans.size() * 3 / 4;
    feed(m, d, 0, at);
    if (loops) {
      ASSERT_GT(m.submapGraph().poseGraph().loopEdgeCount(), 0u) << "saved after loops closed";
      ASSERT_GT(m.submapGraph().staleness(), 0.0) << "a submap drawn away from the graph's pose";
    }
    const std::string live = dir.file("live.fzs"), settled = dir.file("settled.fzs");
    io::writeStateFile(live, io::mapperSections(m));
    io::saveMapperState(settled, m);
    std::unique_ptr<Mapper> a = io::loadMapperState(live), b = io::loadMapperState(settled);
    expectSameRun(*a, *b);
    feed(*a, d, at, d.scans.size());
    feed(*b, d, at, d.scans.size());
    a->finish();
    b->finish();
    expectSameRun(*a, *b);
  }
}

TEST(StateMapper, AStateTakenAndDrawnApartLeavesTheLiveRunAsItWas) {
  // What ~save_state does: the sections taken from the live mapper (not
  // settled), the map a load of them draws drawn by a load of its own; the
  // live run then goes on exactly as one that was never saved, and the map
  // drawn apart is the one a load of the written file draws.
  const Drive d = officeDrive(2);
  ScratchDir dir;
  for (const bool loops : {true, false}) {
    const MapperOptions o = loops ? loopOptions() : scanToMapOptions();
    Mapper saved(o), never(o);
    const size_t at = d.scans.size() * 3 / 4;
    feed(saved, d, 0, at);
    feed(never, d, 0, at);
    io::StateFile state;
    state.sections = io::mapperSections(saved);
    const std::unique_ptr<Mapper> drawn = io::mapperFromState(state);
    const std::string path = dir.file("state.fzs");
    io::writeStateFile(path, state.sections);
    expectSameMap(drawn->map(), io::loadMapperState(path)->map());
    feed(saved, d, at, d.scans.size());
    feed(never, d, at, d.scans.size());
    saved.finish();
    never.finish();
    expectSameRun(saved, never);
  }
}

TEST(StateMapper, TheOpenSubmapsRegistrationsComeBackForItsSequentialEdge) {
  // Sequential edges weighted by the registrations: the open submap's
  // accumulated covariances are saved, so the edge that closes it after the
  // load is the uninterrupted run's, to the bit.
  const Drive d = officeDrive(2);
  MapperOptions o = loopOptions();
  o.loop_closure.sequential_registration_weight = 10.0;
  SavedHalfway s(o, d);
  const RegistrationSpread &a = s.whole.submapGraph().openSpread(),
                           &b = s.resumed->submapGraph().openSpread();
  ASSERT_GT(a.count, 0u) << "saved inside a submap";
  EXPECT_EQ(a.count, b.count);
  EXPECT_TRUE(a.sum == b.sum && a.last == b.last);
  feed(s.whole, d, s.half, d.scans.size());
  feed(*s.resumed, d, s.half, d.scans.size());
  s.whole.finish();
  s.resumed->finish();
  expectSameRun(s.whole, *s.resumed);
  const auto &ea = s.whole.submapGraph().poseGraph().edges(),
             &eb = s.resumed->submapGraph().poseGraph().edges();
  ASSERT_EQ(ea.size(), eb.size());
  size_t anisotropic = 0;
  for (size_t k = 0; k < ea.size(); ++k) {
    EXPECT_TRUE(ea[k].information == eb[k].information) << "edge " << k;
    anisotropic +=
        ea[k].kind == EdgeKind::Sequential && ea[k].information(0, 0) != ea[k].information(1, 1);
  }
  EXPECT_GT(anisotropic, 0u);
}

TEST(StateMapper, LoopsWaitingForAgreementAreHeldAgainAfterALoad) {
  // Every loop in the weak band: each waits for a second one to agree.
  MapperOptions o = loopOptions();
  o.loop_closure.min_score = 0.99;
  o.loop_closure.weak_min_score = 0.6;
  const Drive d = officeDrive(2);
  ScratchDir dir;
  const std::string path = dir.file("pending.fzs");
  Mapper whole(o);
  size_t k = 0;
  while (k < d.scans.size() && whole.submapGraph().pendingLoops().empty())
    whole.addScan(d.scans[k], d.odom[k]), ++k;
  ASSERT_LT(k, d.scans.size()) << "no loop was held";
  io::saveMapperState(path, whole);
  std::unique_ptr<Mapper> resumed = io::loadMapperState(path);
  auto ids = [](const Mapper& m) {
    std::vector<size_t> v;
    for (const auto& p : m.submapGraph().pendingLoops()) v.push_back(p.id);
    return v;
  };
  EXPECT_EQ(ids(whole), ids(*resumed));
  feed(whole, d, k, d.scans.size());
  feed(*resumed, d, k, d.scans.size());
  whole.finish();
  resumed->finish();
  EXPECT_GT(whole.submapGraph().poseGraph().loopEdgeCount(), 0u) << "held loops agreed";
  expectSameRun(whole, *resumed);
  EXPECT_EQ(ids(whole), ids(*resumed));
}

TEST(StateMapper, WithoutLoopClosureTheMapIsDrawnFromTheKeptScans) {
  const Drive d = officeDrive(1);
  SavedHalfway s(scanToMapOptions(), d);
  // The file keeps the integrated scans, not the grid, and the map drawn
  // from them on load is the saved one, every field of every cell.
  const io::StateFile file = io::readStateFile(s.path);
  EXPECT_TRUE(file.has("scans"));
  EXPECT_FALSE(file.has("map"));
  ASSERT_GT(s.whole.scansIntegrated(), 20u);
  EXPECT_EQ(s.resumed->keptScans().size(), s.whole.scansIntegrated());
  expectSameRun(s.whole, *s.resumed);
  // And both go on alike.
  feed(s.whole, d, s.half, d.scans.size());
  feed(*s.resumed, d, s.half, d.scans.size());
  expectSameRun(s.whole, *s.resumed);
}

TEST(StateMapper, WithoutLoopClosureScansNotInMillimetresAreDrawnAgainOnSave) {
  // Ranges the kept scans round to the millimetre: the live map is not quite
  // their drawing, so the save draws it from them (as the load does) and
  // both runs go on alike.
  const Drive d = officeDrive(1, false);
  ASSERT_FALSE(CompactScan(d.scans[0], Pose2D()).exact());
  SavedHalfway s(scanToMapOptions(), d);
  expectSameRun(s.whole, *s.resumed);
  feed(s.whole, d, s.half, d.scans.size());
  feed(*s.resumed, d, s.half, d.scans.size());
  expectSameRun(s.whole, *s.resumed);
}

TEST(StateMapper, ANewLogStartsAtTheGivenPose) {
  // The second half as a log of its own: odometry from zero, the first scan
  // registered from the saved last pose (resumeAt), not from the old
  // odometry. The resumed poses follow the uninterrupted run's closely.
  const Drive d = officeDrive(1);
  SavedHalfway s(loopOptions(), d);
  Mapper& whole = s.whole;
  std::unique_ptr<Mapper>& resumed = s.resumed;
  const size_t half = s.half;
  feed(whole, d, half, d.scans.size());
  resumed->resumeAt(*resumed->lastPose());
  const Pose2D origin = d.odom[half];
  for (size_t k = half; k < d.scans.size(); ++k)
    resumed->addScan(d.scans[k], origin.between(d.odom[k]));
  ASSERT_EQ(resumed->trajectory().size(), whole.trajectory().size());
  double worst = 0.0;
  for (size_t i = half; i < whole.trajectory().size(); ++i) {
    const Pose2D a = whole.trajectory()[i].base_pose, b = resumed->trajectory()[i].base_pose;
    worst = std::max(worst, std::hypot(a.x - b.x, a.y - b.y));
  }
  EXPECT_LT(worst, 0.05) << "m from the uninterrupted run";
}

TEST(StateMapper, TheRunChoosesTheModeAndTheGlobalSearchTheStateTheRest) {
  // relocalization/* and mapper/mode do not shape the saved map: a run's own
  // values are used (and not reported as overridden); what shaped the map
  // stays the state's.
  const Drive d = officeDrive(1);
  ScratchDir dir;
  const std::string path = dir.file("state.fzs");
  const MapperOptions saved = loopOptions();
  Mapper m(saved);
  feed(m, d, 0, 40);
  io::saveMapperState(path, m);
  MapperOptions run = saved;
  run.relocalization.bounds_per_scan = saved.relocalization.bounds_per_scan / 4;
  run.relocalization.lost_bounds_per_scan = saved.relocalization.lost_bounds_per_scan * 2;
  run.mode = MapperMode::Localization;
  run.registration.window_xy = saved.registration.window_xy * 2;
  const std::unique_ptr<Mapper> loaded = io::loadMapperState(path, &run);
  EXPECT_EQ(loaded->options().relocalization.bounds_per_scan, run.relocalization.bounds_per_scan);
  EXPECT_EQ(loaded->options().relocalization.lost_bounds_per_scan,
            run.relocalization.lost_bounds_per_scan);
  EXPECT_EQ(loaded->options().registration.window_xy, saved.registration.window_xy);
  const std::vector<std::string> differ = io::optionDifferences(loaded->options(), run);
  ASSERT_EQ(differ.size(), 1u);
  EXPECT_EQ(differ[0].rfind("registration/window_xy: ", 0), 0u) << differ[0];
  // Without the run's options the state's own are used.
  EXPECT_EQ(io::loadMapperState(path)->options().relocalization.bounds_per_scan,
            saved.relocalization.bounds_per_scan);
}

TEST(StateMapper, DamagedOrNewerFilesAreRefusedWithAMessage) {
  const Drive d = officeDrive(1);
  ScratchDir dir;
  const std::string path = dir.file("state.fzs"), bad = dir.file("bad.fzs");
  Mapper m(loopOptions());
  feed(m, d, 0, 60);
  io::saveMapperState(path, m);
  const std::vector<uint8_t> bytes = readBytes(path);
  ASSERT_TRUE(loadRefusal(path).empty()) << loadRefusal(path);

  writeBytes(bad, bytes, bytes.size() / 2);
  EXPECT_NE(loadRefusal(bad).find(bad + ": truncated"), std::string::npos) << loadRefusal(bad);

  std::vector<uint8_t> flipped = bytes;
  flipped[bytes.size() - 20] ^= 0x01;  // inside the last section
  writeBytes(bad, flipped, flipped.size());
  EXPECT_NE(loadRefusal(bad).find("is corrupt (CRC mismatch)"), std::string::npos)
      << loadRefusal(bad);

  std::vector<uint8_t> newer = bytes;
  newer[8] = static_cast<uint8_t>(io::kStateFormatVersion + 1);
  writeBytes(bad, newer, newer.size());
  EXPECT_NE(loadRefusal(bad).find("newer fuzzy_slam"), std::string::npos) << loadRefusal(bad);

  // Version 1 (the map cell by cell without loop closure) is refused.
  std::vector<uint8_t> older = bytes;
  older[8] = 1;
  writeBytes(bad, older, older.size());
  EXPECT_NE(loadRefusal(bad).find(bad + ": state format version 1, this build reads 2"),
            std::string::npos)
      << loadRefusal(bad);
}

TEST(StateMapper, SectionsThatDisagreeAreRefusedNamingWhat) {
  const Drive d = officeDrive(1);
  ScratchDir dir;
  const std::string bad = dir.file("bad.fzs");
  Mapper m(loopOptions()), shorter(loopOptions());
  feed(m, d, 0, 60);
  feed(shorter, d, 0, 30);
  m.settle();
  shorter.settle();
  auto replaced = [&](const std::string& name, const StateSection& by) {
    std::vector<StateSection> s = io::mapperSections(m);
    for (StateSection& x : s)
      if (x.name == name) x = by;
    io::writeStateFile(bad, s);
    return loadRefusal(bad);
  };
  auto sectionOf = [](const Mapper& from, const std::string& name) {
    for (const StateSection& x : io::mapperSections(from))
      if (x.name == name) return x;
    return StateSection();
  };
  // A trajectory of another run's length.
  std::string why = replaced("trajectory", sectionOf(shorter, "trajectory"));
  EXPECT_NE(why.find(bad + ": sections disagree: the trajectory has"), std::string::npos) << why;
  // An edge naming a node that does not exist.
  io::StateWriter w;
  w.u64(1);
  w.f64(0), w.f64(0), w.f64(0);
  w.u64(1);
  w.u64(0), w.u64(7);
  for (int i = 0; i < 3 + 9; ++i) w.f64(i < 3 ? 0.0 : 1.0);
  w.u8(0);
  w.f64(1.0);
  why = replaced("pose_graph", {"pose_graph", w.take()});
  EXPECT_NE(why.find("section 'pose_graph': edge 0 names node 7, which does not exist (1 nodes)"),
            std::string::npos)
      << why;
  // Submaps anchored at nodes a shorter graph does not have.
  why = replaced("pose_graph", sectionOf(shorter, "pose_graph"));
  EXPECT_NE(why.find("sections disagree: submap"), std::string::npos) << why;
  // A loop held for agreement that the loop log does not have.
  io::StateWriter held;
  held.u64(1);
  held.u64(m.submapGraph().loopCandidates().size());
  why = replaced("pending_loops", {"pending_loops", held.take()});
  EXPECT_NE(why.find("sections disagree: loop candidate " +
                     std::to_string(m.submapGraph().loopCandidates().size()) +
                     " is held for agreement but the log has"),
            std::string::npos)
      << why;
  // Without loop closure: kept scans of another run's length.
  const MapperOptions off = scanToMapOptions();
  Mapper m_off(off), shorter_off(off);
  feed(m_off, d, 0, 60);
  feed(shorter_off, d, 0, 30);
  std::vector<StateSection> sections = io::mapperSections(m_off);
  for (StateSection& x : sections)
    if (x.name == "scans") x = sectionOf(shorter_off, "scans");
  io::writeStateFile(bad, sections);
  why = loadRefusal(bad);
  EXPECT_NE(
      why.find(bad + ": sections disagree: " + std::to_string(m_off.scansIntegrated()) +
               " scans integrated but " + std::to_string(shorter_off.scansIntegrated()) + " kept"),
      std::string::npos)
      << why;
  // A section missing altogether.
  std::vector<StateSection> s = io::mapperSections(m);
  s.erase(s.begin() + 4);
  io::writeStateFile(bad, s);
  EXPECT_NE(loadRefusal(bad).find("no section 'submaps'"), std::string::npos) << loadRefusal(bad);
}

TEST(StateMapper, FlippedBytesUnderAValidChecksumEndInAClearErrorOrALoad) {
  // Bytes changed inside a section with its CRC made to match (a file
  // written wrong, not damaged later): every decoder and check either
  // refuses it with a StateFileError or loads it; nothing else escapes.
  const Drive d = officeDrive(1);
  ScratchDir dir;
  const std::string bad = dir.file("bad.fzs");
  Mapper m(loopOptions());
  feed(m, d, 0, 60);
  m.settle();
  const std::vector<StateSection> good = io::mapperSections(m);
  size_t refused = 0, loaded = 0;
  for (size_t s = 1; s < good.size(); ++s) {  // options: test_state_file
    const size_t n = good[s].bytes.size();
    for (size_t k = 0; k < 16 && n > 0; ++k) {
      std::vector<StateSection> sections = good;
      const size_t at = (k * 7919 + s * 104729) % n;
      sections[s].bytes[at] ^= static_cast<uint8_t>(1u << (k % 8));
      io::writeStateFile(bad, sections);
      try {
        io::loadMapperState(bad);
        ++loaded;
      } catch (const io::StateFileError& e) {
        ++refused;
        EXPECT_EQ(std::string(e.what()).rfind(bad + ": ", 0), 0u) << e.what();
      } catch (const std::exception& e) {
        ADD_FAILURE() << "section " << good[s].name << " byte " << at << ": " << e.what();
      }
    }
  }
  std::printf("%zu refused, %zu loaded\n", refused, loaded);
  EXPECT_GT(refused, 0u);
}
