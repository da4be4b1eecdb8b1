#pragma once

#include <pcl/common/point_tests.h>
#include <pcl/console/print.h>
#include <pcl/point_cloud.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "sfcnet/sfcnet.h"

namespace sfcnet {
namespace detail {

/// Per-point answers of one detection run, aligned with the indices it ran on.
struct Answers {
  std::vector<std::uint8_t> labels;  ///< 1 sharp, 0 smooth
  std::vector<float> scores;         ///< sharpness in [0,1]
  std::vector<float> displacements;  ///< 3 floats per point (input units; zero when smooth)
  std::vector<float> moved;          ///< consolidated positions, 3 floats per point
};

/// Runs the C ABI on the points `indices` of `cloud` (copied into a packed array, NaN points
/// passed through and skipped by the library). Returns false (after printing PCL's error) on
/// failure.
template <typename PointT>
bool runDetection(const pcl::PointCloud<PointT>& cloud, const pcl::Indices& indices, const sfcnet_params& params,
                  Answers& out, const std::string& name) {
  std::vector<float> xyz(3 * indices.size());
  for (std::size_t j = 0; j < indices.size(); ++j) {
    const PointT& p = cloud[indices[j]];
    xyz[3 * j] = p.x;
    xyz[3 * j + 1] = p.y;
    xyz[3 * j + 2] = p.z;
  }
  const std::size_t n = indices.size();
  out.labels.assign(n, 0);
  out.scores.assign(n, 0.0f);
  out.displacements.assign(3 * n, 0.0f);
  out.moved = xyz;
  if (indices.empty()) return true;
  sfcnet_params p = params;
  p.skip_non_finite = 1;
  sfcnet_result* raw = nullptr;
  const sfcnet_status st = sfcnet_detect(&p, xyz.data(), n, 3 * sizeof(float), &raw);
  if (st != SFCNET_OK) {
    PCL_ERROR("[sfcnet::%s] %s\n", name.c_str(), sfcnet_last_error());
    return false;
  }
  // Owned by RAII: an allocation failure while copying frees the result.
  struct Free {
    void operator()(sfcnet_result* r) const noexcept { sfcnet_result_free(r); }
  };
  const std::unique_ptr<sfcnet_result, Free> r(raw);
  const std::uint8_t* l = sfcnet_result_labels(r.get());
  const float* sc = sfcnet_result_scores(r.get());
  const float* d = sfcnet_result_displacements(r.get());
  const float* c = sfcnet_result_consolidated(r.get());
  out.labels.assign(l, l + n);
  out.scores.assign(sc, sc + n);
  out.displacements.assign(d, d + 3 * n);
  out.moved.assign(c, c + 3 * n);
  return true;
}

}  // namespace detail
}  // namespace sfcnet
