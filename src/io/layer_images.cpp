#include "fuzzy_slam/io/layer_images.h"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

namespace fuzzy_slam {
namespace io {

cv::Mat layerImage(const FuzzyGrid& grid, Layer layer, int& ix0, int& iy0, LayerImageStyle style) {
  auto grey = [&](float v) {
    const long g = std::lround(255.0 * std::clamp(static_cast<double>(v), 0.0, 1.0));
    return static_cast<unsigned char>(style.dark_on_white ? 255 - g : g);
  };
  const int type = style.colour ? CV_8UC3 : CV_8UC1;
  int x1, y1;
  if (!grid.bounds(ix0, iy0, x1, y1)) {
    ix0 = iy0 = 0;
    return cv::Mat(1, 1, type, cv::Scalar::all(grey(0.f)));
  }
  const int w = x1 - ix0 + 1, h = y1 - iy0 + 1;
  cv::Mat img(h, w, type, cv::Scalar::all(grey(grid.unseenValue(layer))));
  grid.forEachCell(layer, [&](int ix, int iy, float v, bool) {
    const int cx = ix - ix0, cy = iy - iy0;
    if (cx < 0 || cy < 0 || cx >= w || cy >= h) return;
    const unsigned char g = grey(v);
    if (style.colour)
      img.at<cv::Vec3b>(h - 1 - cy, cx) = cv::Vec3b(g, g, g);
    else
      img.at<unsigned char>(h - 1 - cy, cx) = g;
  });
  return img;
}

void writeLayerPng(const std::string& path, const FuzzyGrid& grid, Layer layer) {
  int ix0, iy0;
  writeImage(path, layerImage(grid, layer, ix0, iy0));
}

void writeImage(const std::string& path, const cv::Mat& img) {
  bool ok = false;
  try {
    ok = cv::imwrite(path, img);
  } catch (const cv::Exception& e) {
    throw std::runtime_error(path + ": cannot write image: " + e.what());
  }
  if (!ok) throw std::runtime_error(path + ": cannot write image");
}

}  // namespace io
}  // namespace fuzzy_slam
