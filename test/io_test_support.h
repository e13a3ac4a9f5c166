// Helpers for the io tests: where the shared datasets are, and scratch files.
#pragma once

#include <gtest/gtest.h>
#include <limits.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace fuzzy_slam {
namespace test {

// ../shared/datasets next to the checkout, or $FUZZY_SLAM_DATASETS.
inline std::string datasetsDir() {
  if (const char* env = std::getenv("FUZZY_SLAM_DATASETS")) return env;
  return std::string(FUZZY_SLAM_SOURCE_DIR) + "/../shared/datasets";
}

// ../shared/fuzz-cases next to the checkout (hostile inputs), or
// $FUZZY_SLAM_FUZZ_CASES.
inline std::string fuzzCasesDir() {
  if (const char* env = std::getenv("FUZZY_SLAM_FUZZ_CASES")) return env;
  return std::string(FUZZY_SLAM_SOURCE_DIR) + "/../shared/fuzz-cases";
}

inline bool fileExists(const std::string& path) {
  struct stat st;
  return stat(path.c_str(), &st) == 0;
}

// A tool built next to the running test binary (devel/lib/fuzzy_slam/NAME).
inline std::string toolBinary(const std::string& name) {
  char buf[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof(buf) - 1);
  const std::string self(buf, n > 0 ? n : 0);
  return self.substr(0, self.rfind('/')) + "/" + name;
}

// A whole file's bytes, and the first n of `bytes` written as a file.
inline std::vector<uint8_t> readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(in)),
                              std::istreambuf_iterator<char>());
}
inline void writeBytes(const std::string& path, const std::vector<uint8_t>& bytes, size_t n) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), n);
}

// A fresh directory under the test temp dir, removed with its files at the end.
class ScratchDir {
 public:
  ScratchDir() {
    std::string tmpl = ::testing::TempDir() + "fuzzy_slam_io_XXXXXX";
    path_ = mkdtemp(&tmpl[0]) ? tmpl : std::string();
  }
  ~ScratchDir() {
    if (!path_.empty()) std::system(("rm -rf '" + path_ + "'").c_str());
  }
  const std::string& path() const { return path_; }
  std::string file(const std::string& name) const { return path_ + "/" + name; }
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(file(name)) << text;
    return file(name);
  }

 private:
  std::string path_;
};

}  // namespace test
}  // namespace fuzzy_slam
