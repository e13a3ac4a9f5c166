#include "fuzzy_slam/ros/map_saver.h"

#include <stdexcept>

#include "fuzzy_slam/io/layer_images.h"
#include "fuzzy_slam/io/map_server_files.h"

namespace fuzzy_slam {
namespace ros_layer {

std::vector<std::string> saveMapFiles(const Mapper& mapper, const std::string& prefix) {
  return saveMapFiles(mapper.map(), mapper.options().occupancy, prefix);
}

std::vector<std::string> saveMapFiles(const FuzzyGrid& grid, const OccupancyRule& rule,
                                      const std::string& prefix) {
  if (prefix.empty()) throw std::runtime_error("save_map: empty path");
  // An empty map would write a 0x0 PGM that map_server refuses: say so instead.
  if (grid.empty()) throw std::runtime_error("save_map: the map is empty (no scan mapped yet)");
  std::vector<std::string> files;
  io::writeMapServer(prefix + ".yaml", io::occupancyFrom(grid, rule));
  files.push_back(prefix + ".yaml");
  files.push_back(prefix + ".pgm");
  const std::pair<Layer, const char*> layers[] = {{Layer::Occupied, "_occupied.png"},
                                                  {Layer::Space, "_space.png"},
                                                  {Layer::Combined, "_combined.png"}};
  for (const auto& [layer, suffix] : layers) {
    io::writeLayerPng(prefix + suffix, grid, layer);
    files.push_back(prefix + suffix);
  }
  return files;
}

}  // namespace ros_layer
}  // namespace fuzzy_slam
