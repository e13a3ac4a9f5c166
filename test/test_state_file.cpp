// The state file's container (io/state_file.h): values round-trip exactly;
// a truncated, corrupt, foreign or newer file is refused with a message that
// names the file, before any section reaches a decoder.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>

#include "fuzzy_slam/io/mapper_params.h"
#include "fuzzy_slam/io/state_file.h"
#include "fuzzy_slam/io/state_options.h"
#include "fuzzy_slam/parameter_table.h"
#include "io_test_support.h"

using namespace fuzzy_slam::io;
using fuzzy_slam::test::readBytes;
using fuzzy_slam::test::ScratchDir;
using fuzzy_slam::test::writeBytes;

namespace {

// Two sections: every value type, and an empty one.
std::vector<StateSection> sample() {
  StateWriter w;
  w.u8(0xab);
  w.u16(0xbeef);
  w.u32(0xdeadbeef);
  w.u64(0x0123456789abcdefull);
  w.i32(-42);
  w.f32(-1.5e-7f);
  w.f64(M_PI);
  w.f64(std::numeric_limits<double>::infinity());
  w.str("mapper/seed=7");
  w.f32s({0.0f, 1.25f, -3.5f});
  w.u16s({0, 65535, 4095});
  return {{"values", w.take()}, {"empty", {}}};
}

// The message a read of `path` throws, or "" when it reads.
std::string refusal(const std::string& path) {
  try {
    readStateFile(path);
  } catch (const StateFileError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(StateFile, ValuesRoundTripExactly) {
  ScratchDir dir;
  const std::string path = dir.file("state.fzs");
  writeStateFile(path, sample());
  const StateFile file = readStateFile(path);
  EXPECT_EQ(file.version, kStateFormatVersion);
  ASSERT_EQ(file.sections.size(), 2u);
  EXPECT_TRUE(file.has("empty"));
  EXPECT_TRUE(file.section("empty").empty());
  StateReader r(file, "values");
  EXPECT_EQ(r.u8(), 0xab);
  EXPECT_EQ(r.u16(), 0xbeef);
  EXPECT_EQ(r.u32(), 0xdeadbeefu);
  EXPECT_EQ(r.u64(), 0x0123456789abcdefull);
  EXPECT_EQ(r.i32(), -42);
  EXPECT_EQ(r.f32(), -1.5e-7f);
  EXPECT_EQ(r.f64(), M_PI);
  EXPECT_TRUE(std::isinf(r.f64()));
  EXPECT_EQ(r.str(), "mapper/seed=7");
  EXPECT_EQ(r.f32s(), (std::vector<float>{0.0f, 1.25f, -3.5f}));
  EXPECT_EQ(r.u16s(), (std::vector<uint16_t>{0, 65535, 4095}));
  EXPECT_TRUE(r.atEnd());
  EXPECT_NO_THROW(r.expectEnd());
  // A section nobody wrote is an error naming it and the file.
  try {
    StateReader missing(file, "graph");
    ADD_FAILURE() << "a missing section was read";
  } catch (const StateFileError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": no section 'graph' in the state file");
  }
}

// Cut at every length short of the whole: refused each time, naming the file.
TEST(StateFile, TruncatedFileIsRefusedAtEveryLength) {
  ScratchDir dir;
  const std::string path = dir.file("state.fzs"), cut = dir.file("cut.fzs");
  writeStateFile(path, sample());
  const std::vector<uint8_t> whole = readBytes(path);
  ASSERT_GT(whole.size(), 60u);
  for (size_t n = 0; n < whole.size(); ++n) {
    writeBytes(cut, whole, n);
    const std::string why = refusal(cut);
    ASSERT_FALSE(why.empty()) << "a file cut at " << n << " of " << whole.size() << " bytes read";
    EXPECT_EQ(why.rfind(cut + ": ", 0), 0u) << why;
  }
  writeBytes(cut, whole, whole.size() - 3);
  EXPECT_NE(refusal(cut).find("truncated"), std::string::npos) << refusal(cut);
}

// One flipped bit in a section's bytes: the CRC names the section.
TEST(StateFile, CorruptSectionIsRefusedByItsChecksum) {
  ScratchDir dir;
  const std::string path = dir.file("state.fzs");
  writeStateFile(path, sample());
  std::vector<uint8_t> bytes = readBytes(path);
  // magic 8, version 4, count 4, name length 2, "values" 6, size 8, crc 4.
  const size_t first_value = 8 + 4 + 4 + 2 + 6 + 8 + 4;
  bytes[first_value + 5] ^= 0x10;
  writeBytes(path, bytes, bytes.size());
  EXPECT_EQ(refusal(path), path + ": section 'values' is corrupt (CRC mismatch)");
}

TEST(StateFile, NewerOlderOrForeignFileIsRefused) {
  ScratchDir dir;
  const std::string path = dir.file("state.fzs");
  writeStateFile(path, sample());
  std::vector<uint8_t> bytes = readBytes(path);
  bytes[8] = static_cast<uint8_t>(kStateFormatVersion + 1);
  writeBytes(path, bytes, bytes.size());
  const std::string newer = refusal(path);
  EXPECT_NE(newer.find("state format version " + std::to_string(kStateFormatVersion + 1)),
            std::string::npos)
      << newer;
  EXPECT_NE(newer.find("newer fuzzy_slam"), std::string::npos) << newer;
  // Version 1 held the map cell by cell: refused, saying so.
  bytes[8] = static_cast<uint8_t>(kOldestStateFormatVersion - 1);
  writeBytes(path, bytes, bytes.size());
  const std::string older = refusal(path);
  EXPECT_NE(older.find("state format version " + std::to_string(kOldestStateFormatVersion - 1) +
                       ", this build reads " + std::to_string(kOldestStateFormatVersion) + " to "),
            std::string::npos)
      << older;
  EXPECT_NE(older.find("older fuzzy_slam"), std::string::npos) << older;
  // A map_server image and an empty file are not state files.
  const std::string pgm = dir.write("map.pgm", "P5\n# map\n2 2\n255\n\xff\xff\x00\xcd");
  EXPECT_EQ(refusal(pgm), pgm + ": not a fuzzy_slam state file (no FZSLAMST mark at its start)");
  EXPECT_NE(refusal(dir.write("empty.fzs", "")).find("not a fuzzy_slam state file"),
            std::string::npos);
  EXPECT_NE(refusal(dir.file("absent.fzs")).find(dir.file("absent.fzs") + ": cannot open"),
            std::string::npos);
  // Bytes after the end mark: not the file that was written.
  writeStateFile(path, sample());
  bytes = readBytes(path);
  bytes.push_back(0);
  writeBytes(path, bytes, bytes.size());
  EXPECT_NE(refusal(path).find("no end mark"), std::string::npos) << refusal(path);
}

// A count that promises more than the section holds is refused before it is
// allocated (a corrupt count must not become a runaway allocation).
TEST(StateFile, ReaderRefusesCountsBeyondTheSection) {
  ScratchDir dir;
  const std::string path = dir.file("state.fzs");
  StateWriter w;
  w.u64(1ull << 40);  // "a trillion floats follow"
  w.f32(1.0f);
  writeStateFile(path, {{"layer", w.take()}});
  const StateFile file = readStateFile(path);
  StateReader r(file, "layer");
  try {
    r.f32s();
    ADD_FAILURE() << "a count beyond the section was taken";
  } catch (const StateFileError& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": section 'layer': a count of 1099511627776"),
              std::string::npos)
        << e.what();
  }
  // A decoder that leaves bytes unread says so.
  StateReader partial(file, "layer");
  partial.u32();
  EXPECT_THROW(partial.expectEnd(), StateFileError);
  EXPECT_THROW(
      {
        StateReader past(file, "layer");
        past.u64();
        past.u64();
      },
      StateFileError);
}

// A save into a folder that cannot be written: an error naming the path; a
// save over an existing file replaces it whole (no temporary left behind).
TEST(StateFile, UnwritablePathIsAClearErrorAndSavesReplaceWhole) {
  ScratchDir dir;
  const std::string nowhere = dir.file("no/such/folder/state.fzs");
  try {
    writeStateFile(nowhere, sample());
    ADD_FAILURE() << "wrote into a missing folder";
  } catch (const StateFileError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(nowhere + ": cannot write (", 0), 0u) << e.what();
  }
  const std::string path = dir.file("state.fzs");
  writeStateFile(path, sample());
  StateWriter w;
  w.str("second");
  writeStateFile(path, {{"only", w.take()}});
  const StateFile file = readStateFile(path);
  ASSERT_EQ(file.sections.size(), 1u);
  EXPECT_EQ(StateReader(file, "only").str(), "second");
  const int leftovers = std::system(("ls '" + dir.path() + "' | grep -q tmp").c_str());
  EXPECT_NE(leftovers, 0) << "a temporary file was left in " << dir.path();
}

// The options a run was shaped by come back exactly (not at --list-params'
// 6 digits), and a value this build refuses is named.
TEST(StateOptions, EveryParameterComesBackExactly) {
  fuzzy_slam::MapperOptions o;
  applyParams(o, {{"sensor/profile", "sick_lms"},
                  {"registration/window_xy", "0.123456789012"},
                  {"sensor/k_table_range", "0,1.000000001,30"},
                  {"sensor/k_table_value", "0.9,0.5,0.1"},
                  {"loop_closure/enabled", "true"},
                  {"mapper/seed", "4242"},
                  {"mapper/motion_model", "cmd_vel"}});
  ScratchDir dir;
  const std::string path = dir.file("state.fzs");
  writeStateFile(path, {optionsSection(o)});
  const fuzzy_slam::MapperOptions back = optionsFromState(readStateFile(path));
  for (const fuzzy_slam::MapperParameter& p : fuzzy_slam::mapperParameters()) {
    EXPECT_EQ(paramText(p, back), paramText(p, o)) << p.name;
    if (p.kind == fuzzy_slam::ParameterKind::Real) {
      EXPECT_EQ(p.real(const_cast<fuzzy_slam::MapperOptions&>(back)),
                p.real(const_cast<fuzzy_slam::MapperOptions&>(o)))
          << p.name;
    }
  }
  EXPECT_EQ(back.registration.window_xy, 0.123456789012);
  EXPECT_EQ(back.sensor.name, "sick_lms");
  EXPECT_TRUE(back.loop_closure.enabled);
}

TEST(StateOptions, UnknownOrOutOfRangeParametersAreRefusedByName) {
  ScratchDir dir;
  const std::string path = dir.file("state.fzs");
  auto refusalOf = [&](const std::string& name, double value) {
    StateWriter w;
    w.u32(1);
    w.str(name);
    w.u8(static_cast<uint8_t>(fuzzy_slam::ParameterKind::Real));
    w.f64(value);
    writeStateFile(path, {{"options", w.take()}});
    try {
      optionsFromState(readStateFile(path));
    } catch (const StateFileError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(refusalOf("registration/warp_factor", 1.0),
            path + ": section 'options': parameter 'registration/warp_factor' is not known to " +
                "this build (a newer fuzzy_slam?)");
  const std::string range = refusalOf("registration/window_xy", -1.0);
  EXPECT_EQ(range.rfind(path + ": section 'options': parameter 'registration/window_xy'", 0), 0u)
      << range;
  EXPECT_NE(range.find("out of range"), std::string::npos) << range;
  EXPECT_EQ(refusalOf("registration/window_xy", 0.5), "");
}
