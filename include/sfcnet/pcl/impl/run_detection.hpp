#pragma once

#include <pcl/common/point_tests.h>
#include <pcl/console/print.h>
#include <pcl/point_cloud.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "sfcnet/sfcnet.hpp"

namespace sfcnet {
namespace detail {

/// Per-point answers of one detection run, aligned with the indices it ran on.
struct Answers {
  std::vector<std::uint8_t> labels;  ///< 1 sharp, 0 smooth
  std::vector<float> scores;         ///< sharpness in [0,1]
  std::vector<float> displacements;  ///< 3 floats per point (input units; zero when smooth)
  std::vector<float> moved;          ///< consolidated positions, 3 floats per point
};

/// Copies the points `indices` of `cloud` into packed `x y z` floats.
template <typename PointT>
std::vector<float> packed(const pcl::PointCloud<PointT>& cloud, const pcl::Indices& indices) {
  std::vector<float> xyz(3 * indices.size());
  for (std::size_t j = 0; j < indices.size(); ++j) {
    const PointT& p = cloud[indices[j]];
    xyz[3 * j] = p.x;
    xyz[3 * j + 1] = p.y;
    xyz[3 * j + 2] = p.z;
  }
  return xyz;
}

/// Every point of `cloud` as packed `x y z` floats.
template <typename PointT>
std::vector<float> packed(const pcl::PointCloud<PointT>& cloud) {
  std::vector<float> xyz(3 * cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    xyz[3 * i] = cloud[i].x;
    xyz[3 * i + 1] = cloud[i].y;
    xyz[3 * i + 2] = cloud[i].z;
  }
  return xyz;
}

/// Runs the C++ API's detection on the points `indices` of `cloud` (NaN points are skipped by
/// the library: smooth, not moved). Returns false (after printing PCL's error with the
/// library's message) on failure, as PCL's filters report errors.
template <typename PointT>
bool runDetection(const pcl::PointCloud<PointT>& cloud, const pcl::Indices& indices, const rs::Config& config,
                  Answers& out, const std::string& name) {
  std::vector<float> xyz = packed(cloud, indices);
  const std::size_t n = indices.size();
  out.labels.assign(n, 0);
  out.scores.assign(n, 0.0f);
  out.displacements.assign(3 * n, 0.0f);
  out.moved = xyz;
  if (indices.empty()) return true;
  rs::Config c = config;
  c.skip_non_finite = true;
  try {
    const rust::Box<rs::Detection> r = rs::detect(xyzSlice(xyz), c);
    const auto l = r->labels();
    const auto sc = r->scores();
    const auto d = r->displacements();
    const auto m = r->consolidated();
    out.labels.assign(l.begin(), l.end());
    out.scores.assign(sc.begin(), sc.end());
    out.displacements.assign(d.begin(), d.end());
    out.moved.assign(m.begin(), m.end());
  } catch (const rust::Error& e) {
    PCL_ERROR("[sfcnet::%s] %s\n", name.c_str(), e.what());
    return false;
  }
  return true;
}

}  // namespace detail
}  // namespace sfcnet
