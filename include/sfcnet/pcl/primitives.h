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
  sfcnet_primitives* raw = nullptr;
  const sfcnet_status st = sfcnet_extract(&params, &cloud[0].x, cloud.size(), sizeof(PointT), &raw);
  if (st != SFCNET_OK) throw Error(st, sfcnet_last_error());
  const std::size_t n = sfcnet_primitives_count(raw);
  out.resize(n);
  for (std::size_t i = 0; i < n; ++i) sfcnet_primitives_get(raw, i, &out[i]);
  if (assignment) {
    const std::int64_t* a = sfcnet_primitives_assignment(raw);
    assignment->assign(a, a + cloud.size());
  }
  sfcnet_primitives_free(raw);
  return out;
}

}  // namespace sfcnet
