/* sfcnet::extractPrimitives: line segments and circles/arcs fitted to a PCL cloud's creases. */
#pragma once

#include <pcl/point_cloud.h>

#include <cstdint>
#include <vector>

#include "sfcnet/pcl/impl/run_detection.hpp"
#include "sfcnet/sfcnet.hpp"

namespace sfcnet {

/// Detects and consolidates the sharp points of `cloud`, then extracts segments and
/// circles/arcs (RANSAC with data-derived defaults), in the cloud's coordinates. NaN points
/// are skipped. When `assignment` is given it receives, per point, the index of its primitive
/// or -1. Throws rust::Error with the library's message on failure.
template <typename PointT>
std::vector<rs::Primitive> extractPrimitives(const pcl::PointCloud<PointT>& cloud,
                                             const rs::Config& config = defaultConfig(),
                                             std::vector<std::int64_t>* assignment = nullptr,
                                             const rs::ExtractConfig& options = rs::default_extract_config()) {
  std::vector<rs::Primitive> out;
  if (cloud.empty()) return out;
  rs::Config c = config;
  c.skip_non_finite = true;
  const std::vector<float> xyz = detail::packed(cloud);
  const rust::Box<rs::Primitives> prims = rs::extract(xyzSlice(xyz), c, options);
  const auto items = prims->primitives();
  out.assign(items.begin(), items.end());
  if (assignment) assignment->assign(prims->assignment().begin(), prims->assignment().end());
  return out;
}

}  // namespace sfcnet
