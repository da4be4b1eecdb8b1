/* sfcnet::reconstructPoisson: consolidate, orient normals over the whole cloud, mesh with
 * pcl::Poisson. */
#pragma once

#include <pcl/PolygonMesh.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/surface/poisson.h>

#include <cstddef>

#include "sfcnet/pcl/impl/run_detection.hpp"
#include "sfcnet/sfcnet.hpp"

namespace sfcnet {

/// The reconstruction hand-off as a PCL cloud: sharp points moved onto their creases,
/// farthest-point subsampled to `n_points` (0: all finite points), normals estimated by PCA and
/// oriented consistently over the whole cloud (PCL's own NormalEstimation orients towards a
/// viewpoint, which is wrong on closed objects).
template <typename PointT>
pcl::PointCloud<pcl::PointNormal> handoffCloud(const pcl::PointCloud<PointT>& cloud, std::size_t n_points = 0,
                                               const rs::Config& config = defaultConfig()) {
  pcl::PointCloud<pcl::PointNormal> out;
  if (cloud.empty()) return out;
  rs::Config c = config;
  c.skip_non_finite = true;
  const std::vector<float> xyz = detail::packed(cloud);
  const rust::Box<rs::Handoff> h = rs::handoff(xyzSlice(xyz), c, n_points);
  const auto p = h->positions();
  const auto q = h->normals();
  out.resize(h->size());
  for (std::size_t i = 0; i < h->size(); ++i) {
    out[i].x = p[3 * i];
    out[i].y = p[3 * i + 1];
    out[i].z = p[3 * i + 2];
    out[i].normal_x = q[3 * i];
    out[i].normal_y = q[3 * i + 1];
    out[i].normal_z = q[3 * i + 2];
  }
  return out;
}

/// Screened Poisson reconstruction (pcl::Poisson, octree `depth`) of the hand-off cloud.
template <typename PointT>
pcl::PolygonMesh reconstructPoisson(const pcl::PointCloud<PointT>& cloud, int depth = 8, std::size_t n_points = 0,
                                    const rs::Config& config = defaultConfig()) {
  auto oriented = pcl::make_shared<pcl::PointCloud<pcl::PointNormal>>(handoffCloud(cloud, n_points, config));
  pcl::Poisson<pcl::PointNormal> poisson;
  poisson.setDepth(depth);
  poisson.setInputCloud(oriented);
  pcl::PolygonMesh mesh;
  poisson.reconstruct(mesh);
  return mesh;
}

}  // namespace sfcnet
