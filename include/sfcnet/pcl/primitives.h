/* sfcnet::extractPrimitives: line segments and circles/arcs fitted to a PCL cloud's creases. */
#pragma once

#include <pcl/point_cloud.h>

#include <cstdint>
#include <vector>

#include "sfcnet/sfcnet.hpp"

namespace sfcnet {

/// Detects and consolidates the sharp points of `cloud`, then extracts segments and
/// circles/arcs (RANSAC with data-derived defaults), in the cloud's coordinates. When
/// `assignment` is given it receives, per point, the index of its primitive or -1.
template <typename PointT>
std::vector<sfcnet_primitive> extractPrimitives(const pcl::PointCloud<PointT>& cloud,
                                                const sfcnet_params& params = defaultParams(),
                                                std::vector<std::int64_t>* assignment = nullptr) {
  std::vector<sfcnet_primitive> out;
  if (cloud.empty()) return out;
  // Owned by RAII: an exception below (allocation) frees the C result.
  const Primitives prims(params, &cloud[0].x, cloud.size(), sizeof(PointT));
  out.reserve(prims.count());
  for (std::size_t i = 0; i < prims.count(); ++i) out.push_back(prims.get(i));
  if (assignment) assignment->assign(prims.assignment(), prims.assignment() + cloud.size());
  return out;
}

}  // namespace sfcnet
