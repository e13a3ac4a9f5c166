// PNG pictures of the fuzzy layers (occupied mu_o, space mu_s, combined eq. 7)
// for people: 8-bit grey, pixel = round(255 * value), image up = +y. Unseen
// cells read as the layer's value there (0 for mu_o and mu_s, u for eq. 7).
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "fuzzy_slam/fuzzy_grid.h"

namespace fuzzy_slam {
namespace io {

// The seen area of `layer` as such an image (1 x 1 for an empty grid); the
// cell of pixel (row, col) is (ix0 + col, iy0 + rows - 1 - row). Drawn cell by
// cell from the tiles. Options: dark on white (255 - grey), and 3 channels
// (grey g as (g, g, g), for drawing on in colour).
struct LayerImageStyle {
  bool dark_on_white = false;
  bool colour = false;
};
cv::Mat layerImage(const FuzzyGrid& grid, Layer layer, int& ix0, int& iy0,
                   LayerImageStyle style = LayerImageStyle());
// Throws std::runtime_error naming the file when it cannot be written.
void writeLayerPng(const std::string& path, const FuzzyGrid& grid, Layer layer);
// Writes `img` (format by the extension); throws std::runtime_error naming
// the path when it cannot.
void writeImage(const std::string& path, const cv::Mat& img);

}  // namespace io
}  // namespace fuzzy_slam
