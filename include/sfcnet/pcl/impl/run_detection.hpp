#pragma once

#include <pcl/common/point_tests.h>
#include <pcl/console/print.h>
#include <pcl/point_cloud.h>

#include <cstdint>
#include <string>
#include <vector>

#include "sfcnet/sfcnet.h"

namespace sfcnet {
namespace detail {

/// Runs the C ABI on the points `indices` of `cloud` (copied into a packed array, NaN points
/// passed through and skipped by the library). Fills one label and three consolidated
/// coordinates per index. Returns false (after printing PCL's error) on failure.
template <typename PointT>
bool runDetection(const pcl::PointCloud<PointT>& cloud, const pcl::Indices& indices, const sfcnet_params& params,
                  std::vector<std::uint8_t>& labels, std::vector<float>& moved, const std::string& name) {
  std::vector<float> xyz(3 * indices.size());
  for (std::size_t j = 0; j < indices.size(); ++j) {
    const PointT& p = cloud[indices[j]];
    xyz[3 * j] = p.x;
    xyz[3 * j + 1] = p.y;
    xyz[3 * j + 2] = p.z;
  }
  labels.assign(indices.size(), 0);
  moved = xyz;
  if (indices.empty()) return true;
  sfcnet_params p = params;
  p.skip_non_finite = 1;
  sfcnet_result* r = nullptr;
  const sfcnet_status st = sfcnet_detect(&p, xyz.data(), indices.size(), 3 * sizeof(float), &r);
  if (st != SFCNET_OK) {
    PCL_ERROR("[sfcnet::%s] %s\n", name.c_str(), sfcnet_last_error());
    return false;
  }
  const std::uint8_t* l = sfcnet_result_labels(r);
  const float* c = sfcnet_result_consolidated(r);
  labels.assign(l, l + indices.size());
  moved.assign(c, c + 3 * indices.size());
  sfcnet_result_free(r);
  return true;
}

}  // namespace detail
}  // namespace sfcnet
