#include "fuzzy_slam/io/map_server_files.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "text_tokens.h"

namespace fuzzy_slam {
namespace io {

namespace {

constexpr unsigned char kOccupiedPixel = 0, kFreePixel = 254, kUnknownPixel = 205;
// map_server's p = (255 - pixel) / 255 is 1, 0.004 and 0.196 for these: these
// thresholds give back occupied, free and unknown.
constexpr double kOccupiedThresh = 0.65, kFreeThresh = 0.196;

std::string pgmPathFor(const std::string& yaml_path) {
  const size_t dot = yaml_path.rfind('.');
  const size_t slash = yaml_path.rfind('/');
  const bool has_ext = dot != std::string::npos && (slash == std::string::npos || dot > slash);
  return (has_ext ? yaml_path.substr(0, dot) : yaml_path) + ".pgm";
}

std::string baseName(const std::string& p) {
  const size_t slash = p.rfind('/');
  return slash == std::string::npos ? p : p.substr(slash + 1);
}

std::string dirName(const std::string& p) {
  const size_t slash = p.rfind('/');
  return slash == std::string::npos ? std::string(".") : p.substr(0, slash);
}

}  // namespace

void writeMapServer(const std::string& yaml_path, const OccupancyRaster& r) {
  const std::string pgm = pgmPathFor(yaml_path);
  FILE* f = std::fopen(pgm.c_str(), "wb");
  if (!f) throw std::runtime_error(pgm + ": cannot write (" + std::strerror(errno) + ")");
  std::fprintf(f, "P5\n# fuzzy_slam map, %.3f m/pix\n%d %d\n255\n", r.resolution, r.width,
               r.height);
  std::vector<unsigned char> row(static_cast<size_t>(r.width));
  // PGM row 0 is the top of the image: the highest y.
  for (int cy = r.height - 1; cy >= 0; --cy) {
    for (int cx = 0; cx < r.width; ++cx) {
      const int8_t v = r.at(cx, cy);
      row[cx] = v == 100 ? kOccupiedPixel : v == 0 ? kFreePixel : kUnknownPixel;
    }
    std::fwrite(row.data(), 1, row.size(), f);
  }
  const bool ok = std::ferror(f) == 0;
  if (std::fclose(f) != 0 || !ok) throw std::runtime_error(pgm + ": write failed");

  std::ofstream y(yaml_path);
  if (!y) throw std::runtime_error(yaml_path + ": cannot write (" + std::strerror(errno) + ")");
  char buf[512];
  std::snprintf(buf, sizeof(buf),
                "image: %s\nresolution: %.6f\norigin: [%.6f, %.6f, 0.0]\nnegate: 0\n"
                "occupied_thresh: %.6g\nfree_thresh: %.6g\n",
                baseName(pgm).c_str(), r.resolution, r.origin_x, r.origin_y, kOccupiedThresh,
                kFreeThresh);
  y << buf;
  if (!y.flush()) throw std::runtime_error(yaml_path + ": write failed");
}

OccupancyRaster readMapServer(const std::string& yaml_path) {
  std::ifstream y(yaml_path);
  if (!y) throw std::runtime_error(yaml_path + ": cannot open");
  OccupancyRaster r;
  std::string image, line;
  double occ = kOccupiedThresh, fre = kFreeThresh, negate = 0;
  size_t n = 0;
  auto fail = [&](const std::string& what) {
    throw std::runtime_error(yaml_path + ":" + std::to_string(n) + ": " + what);
  };
  bool have_res = false, have_origin = false;
  while (std::getline(y, line)) {
    ++n;
    const size_t colon = line.find(':');
    if (line.empty() || line[0] == '#' || colon == std::string::npos) continue;
    const std::string key = line.substr(0, colon);
    std::string value = line.substr(colon + 1);
    const size_t b = value.find_first_not_of(" \t");
    value = b == std::string::npos ? "" : value.substr(b);
    if (key == "image") {
      image = value;
    } else if (key == "origin") {
      for (char& c : value)
        if (c == '[' || c == ']' || c == ',') c = ' ';
      const auto tok = splitWhitespace(value);
      if (tok.size() != 3 || !parseNumber(tok[0], r.origin_x) || !parseNumber(tok[1], r.origin_y))
        fail("origin must be [x, y, yaw]");
      have_origin = true;
    } else {
      double v;
      const bool known = key == "resolution" || key == "negate" || key == "occupied_thresh" ||
                         key == "free_thresh";
      if (!known) continue;
      if (!parseNumber(value, v)) fail("bad number for " + key);
      if (key == "resolution") r.resolution = v, have_res = true;
      if (key == "negate") negate = v;
      if (key == "occupied_thresh") occ = v;
      if (key == "free_thresh") fre = v;
    }
  }
  if (image.empty() || !have_res || !have_origin) fail("needs image, resolution and origin");
  if (negate != 0) fail("negate: 1 is not supported");
  const std::string pgm = image[0] == '/' ? image : dirName(yaml_path) + "/" + image;

  std::ifstream p(pgm, std::ios::binary);
  if (!p) throw std::runtime_error(pgm + ": cannot open");
  std::string magic;
  p >> magic;
  auto skipComments = [&] {
    p >> std::ws;
    while (p.peek() == '#') {
      std::string c;
      std::getline(p, c);
      p >> std::ws;
    }
  };
  int maxval = 0;
  skipComments();
  p >> r.width;
  skipComments();
  p >> r.height;
  skipComments();
  p >> maxval;
  p.get();  // the single whitespace before the pixels
  if (magic != "P5" || !p || r.width <= 0 || r.height <= 0 || maxval != 255)
    throw std::runtime_error(pgm + ": not an 8-bit binary PGM");
  std::vector<unsigned char> pix(static_cast<size_t>(r.width) * r.height);
  p.read(reinterpret_cast<char*>(pix.data()), pix.size());
  if (!p) throw std::runtime_error(pgm + ": truncated");
  r.data.resize(pix.size());
  for (int row = 0; row < r.height; ++row) {
    const int cy = r.height - 1 - row;
    for (int cx = 0; cx < r.width; ++cx) {
      // map_server: p = (255 - value) / 255 with negate = 0.
      const double prob = (255.0 - pix[static_cast<size_t>(row) * r.width + cx]) / 255.0;
      r.data[static_cast<size_t>(cy) * r.width + cx] = prob > occ ? 100 : prob < fre ? 0 : -1;
    }
  }
  return r;
}

}  // namespace io
}  // namespace fuzzy_slam
