// Minimal PCL use of sfcnet: read a PCD, write the consolidated cloud and a Poisson mesh of it,
// and print the number of sharp points. Usage: pcl_filter IN.pcd OUT.pcd [MESH.ply]
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include <iostream>

#include <sfcnet/pcl/reconstruction.h>
#include <sfcnet/pcl/sharp_feature_consolidation.h>
#include <sfcnet/pcl/sharp_feature_detection.h>

int main(int argc, char** argv) {
  if (argc != 3 && argc != 4) {
    std::cerr << "usage: " << argv[0] << " IN.pcd OUT.pcd [MESH.ply]\n";
    return 2;
  }
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  if (pcl::io::loadPCDFile(argv[1], *cloud) != 0) return 1;

  sfcnet::SharpFeatureDetection<pcl::PointXYZ> detect;  // defaults: the learned method, as the CLI's
  detect.setInputCloud(cloud);
  pcl::Indices sharp;
  detect.filter(sharp);

  sfcnet::SharpFeatureConsolidation<pcl::PointXYZ> consolidate;
  consolidate.setInputCloud(cloud);
  pcl::PointCloud<pcl::PointXYZ> out;
  consolidate.filter(out);
  if (pcl::io::savePCDFileBinary(argv[2], out) != 0) return 1;
  if (argc == 4) {
    // Consolidated, normals oriented over the whole cloud, then pcl::Poisson.
    const pcl::PolygonMesh mesh = sfcnet::reconstructPoisson(*cloud, 8);
    if (pcl::io::savePLYFile(argv[3], mesh) != 0) return 1;
  }
  std::cout << sharp.size() << " of " << cloud->size() << " points sharp\n";
  return 0;
}
