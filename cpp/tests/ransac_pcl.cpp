// Independent RANSAC fits with PCL, for cross-checking sfcnet's primitive extraction.
// Usage: ransac_pcl POINTS.xyz line|circle THRESHOLD
// Prints one line: for a line "line px py pz dx dy dz inliers", for a circle
// "circle cx cy cz r nx ny nz inliers" (PCL's SACMODEL_LINE / SACMODEL_CIRCLE3D coefficients).
#include <pcl/ModelCoefficients.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>

int main(int argc, char** argv) {
  if (argc != 4) {
    std::cerr << "usage: ransac_pcl POINTS.xyz line|circle THRESHOLD\n";
    return 2;
  }
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  std::ifstream in(argv[1]);
  float x, y, z;
  while (in >> x >> y >> z) cloud->push_back(pcl::PointXYZ(x, y, z));
  if (cloud->empty()) {
    std::cerr << argv[1] << ": no points\n";
    return 1;
  }
  const std::string kind = argv[2];
  pcl::SACSegmentation<pcl::PointXYZ> seg;
  seg.setOptimizeCoefficients(true);
  seg.setModelType(kind == "line" ? pcl::SACMODEL_LINE : pcl::SACMODEL_CIRCLE3D);
  seg.setMethodType(pcl::SAC_RANSAC);
  seg.setDistanceThreshold(std::atof(argv[3]));
  seg.setMaxIterations(5000);
  seg.setInputCloud(cloud);
  pcl::ModelCoefficients coeffs;
  pcl::PointIndices inliers;
  seg.segment(inliers, coeffs);
  if (inliers.indices.empty()) {
    std::cerr << "no model found\n";
    return 1;
  }
  std::printf("%s", kind.c_str());
  for (float c : coeffs.values) std::printf(" %.9g", c);
  std::printf(" %zu\n", inliers.indices.size());
  return 0;
}
