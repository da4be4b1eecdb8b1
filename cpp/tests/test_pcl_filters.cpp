// The PCL filters against the sfcnet CLI on the same cloud, and PCL conventions (negative mode,
// removed indices, NaN points, organised clouds, every instantiated point type).
#include <gtest/gtest.h>
#include <pcl/common/point_tests.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "sfcnet/pcl/primitives.h"
#include "sfcnet/pcl/reconstruction.h"
#include "sfcnet/pcl/sharp_feature_consolidation.h"
#include "sfcnet/pcl/sharp_feature_detection.h"
#include "sfcnet/sfcnet.hpp"

#ifndef SFCNET_CLI
#error "SFCNET_CLI (path of the sfcnet binary) must be defined by CMake"
#endif
#ifndef SFCNET_EXAMPLE
#error "SFCNET_EXAMPLE (path of the bundled example cloud) must be defined by CMake"
#endif

namespace {

/// Runs `sfcnet detect ARGS` on the example and returns its ASCII PCD output path.
std::string cliDetect(const std::string& args) {
  const std::string out = ::testing::TempDir() + "sfcnet_cli.pcd";
  const std::string cmd = std::string(SFCNET_CLI) + " detect -q --ascii " + args + " " + SFCNET_EXAMPLE + " -o " + out;
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  return out;
}

/// The `sharp` column of an ASCII PCD written by the CLI.
std::vector<int> sharpColumn(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  int col = -1;
  std::vector<int> out;
  bool data = false;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    std::string key;
    ss >> key;
    if (key == "FIELDS") {
      std::string f;
      for (int i = 0; ss >> f; ++i)
        if (f == "sharp") col = i;
    } else if (key == "DATA") {
      data = true;
    } else if (data) {
      std::istringstream row(line);
      std::string tok;
      for (int i = 0; row >> tok; ++i)
        if (i == col) out.push_back(std::stoi(tok));
    }
  }
  return out;
}

}  // namespace

/// Runs `sfcnet detect CLI_ARGS` and the detection filter (`learned` or its defaults) on the
/// same cloud; expects the same labels; returns the filter's sharp count.
static std::size_t compareWithCli(const std::string& cliArgs, bool learned, int passes = 2, bool refine = true) {
  const std::string out = cliDetect(cliArgs);
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  EXPECT_EQ(pcl::io::loadPCDFile(out, *cloud), 0);
  const std::vector<int> expected = sharpColumn(out);
  EXPECT_EQ(expected.size(), cloud->size());
  sfcnet::SharpFeatureDetection<pcl::PointXYZ> det;  // defaults, as a PCL user would
  EXPECT_EQ(det.getMethod(), sfcnet::Method::Learned);  // the CLI's default too
  if (!learned) det.setMethod(sfcnet::Method::Classic);
  EXPECT_EQ(det.getPasses(), 2);  // the CLI's default too
  det.setPasses(passes);
  EXPECT_EQ(det.getPasses(), passes);
  EXPECT_EQ(det.getThin(), -1);
  EXPECT_TRUE(det.getRefine());
  det.setRefine(refine);
  EXPECT_EQ(det.getRefine(), refine);
  det.setInputCloud(cloud);
  pcl::Indices sharp;
  det.filter(sharp);
  std::vector<int> got(cloud->size(), 0);
  for (auto i : sharp) got[i] = 1;
  EXPECT_EQ(got, expected);
  EXPECT_EQ(det.getKSearch(), 24);
  return sharp.size();
}

// The classic detector, named on both sides (the default of both is the learned one).
TEST(SharpFeatureDetection, SameLabelsAsTheCli) {
  const std::size_t nsharp = compareWithCli("--method classic", false);
  EXPECT_GT(nsharp, 100u);

  // Negative mode gives the complement; removed indices are the sharp ones then.
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  ASSERT_EQ(pcl::io::loadPCDFile(cliDetect("--method classic"), *cloud), 0);
  sfcnet::SharpFeatureDetection<pcl::PointXYZ> neg(true);
  neg.setMethod(sfcnet::Method::Classic);
  neg.setInputCloud(cloud);
  neg.setNegative(true);
  pcl::Indices smooth;
  neg.filter(smooth);
  EXPECT_EQ(smooth.size() + nsharp, cloud->size());
  EXPECT_EQ(neg.getRemovedIndices()->size(), nsharp);
}

TEST(SharpFeatureDetection, LearnedSameLabelsAsTheCli) {
  EXPECT_GT(compareWithCli("", true), 100u);  // the CLI's default: the embedded model
  EXPECT_GT(compareWithCli("--passes 3", true, 3), 100u);
  EXPECT_GT(compareWithCli("--refine false", true, 2, false), 100u);
}

// The defaults on both sides: the learned method moves sharp points (the classic one does not),
// so this compares positions that really changed.
TEST(SharpFeatureConsolidation, SamePositionsAsTheCli) {
  const std::string out = ::testing::TempDir() + "sfcnet_cli.pcd";
  const std::string cons = ::testing::TempDir() + "sfcnet_cons.pcd";
  const std::string cmd = std::string(SFCNET_CLI) + " detect -q --ascii " + SFCNET_EXAMPLE + " -o " + out + " --consolidated " + cons;
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>), expected(new pcl::PointCloud<pcl::PointXYZ>);
  ASSERT_EQ(pcl::io::loadPCDFile(out, *cloud), 0);
  ASSERT_EQ(pcl::io::loadPCDFile(cons, *expected), 0);
  sfcnet::SharpFeatureConsolidation<pcl::PointXYZ> f;  // defaults, as a PCL user would
  EXPECT_EQ(f.getMethod(), sfcnet::Method::Learned);
  f.setInputCloud(cloud);
  pcl::PointCloud<pcl::PointXYZ> got;
  f.filter(got);
  ASSERT_EQ(got.size(), expected->size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_FLOAT_EQ(got[i].x, (*expected)[i].x);
    EXPECT_FLOAT_EQ(got[i].z, (*expected)[i].z);
  }
  std::size_t moved = 0;
  for (std::size_t i = 0; i < got.size(); ++i) moved += got[i].x != (*cloud)[i].x || got[i].z != (*cloud)[i].z;
  EXPECT_GT(moved, 100u);
  // Only the sharp points when smooth ones are dropped.
  f.setKeepSmooth(false);
  pcl::PointCloud<pcl::PointXYZ> only;
  f.filter(only);
  const auto labels = sharpColumn(out);
  std::size_t nsharp = 0;
  for (int l : labels) nsharp += l;
  EXPECT_EQ(only.size(), nsharp);
}

TEST(SharpFeatureDetection, OrganisedCloudWithNaNs) {
  // A 40×40 depth image of a folded sheet (a crease along x = 0.5) with missing pixels.
  pcl::PointCloud<pcl::PointXYZRGBNormal>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZRGBNormal>(40, 40));
  for (int r = 0; r < 40; ++r)
    for (int c = 0; c < 40; ++c) {
      auto& p = (*cloud)(c, r);
      const float x = c / 39.0f;
      p.x = x;
      p.y = r / 39.0f;
      p.z = std::fabs(x - 0.5f);
      if (r >= 10 && r < 14 && c >= 5 && c < 9) p.x = p.y = p.z = std::numeric_limits<float>::quiet_NaN();
    }
  cloud->is_dense = false;
  // The classic detector: an open sheet's outer border is no crease to it, while the learned
  // default (trained on closed parts) also marks the border; the point here is PCL's
  // conventions for organised clouds and NaN pixels.
  sfcnet::SharpFeatureDetection<pcl::PointXYZRGBNormal> det;
  det.setMethod(sfcnet::Method::Classic);
  det.setInputCloud(cloud);
  pcl::Indices sharp;
  det.filter(sharp);
  ASSERT_FALSE(sharp.empty());
  for (auto i : sharp) {
    EXPECT_TRUE(pcl::isFinite((*cloud)[i]));
    EXPECT_NEAR((*cloud)[i].x, 0.5f, 0.1f) << "sharp points lie along the crease";
  }
  sfcnet::SharpFeatureConsolidation<pcl::PointXYZRGBNormal> cons;  // the learned default
  cons.setInputCloud(cloud);
  pcl::PointCloud<pcl::PointXYZRGBNormal> out;
  cons.filter(out);
  EXPECT_EQ(out.width, 40u);
  EXPECT_EQ(out.height, 40u);
  EXPECT_TRUE(std::isnan(out(6, 11).x)) << "a missing pixel stays missing";
}

template <typename T>
std::size_t sharpCountOnCube() {
  pcl::PointCloud<T> cloud;
  const int g = 30;
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side)
      for (int a = 0; a < g; ++a)
        for (int b = 0; b < g; ++b) {
          float q[3];
          q[axis] = side ? 1.0f : -1.0f;
          q[(axis + 1) % 3] = -1.0f + (2.0f * a + 1.0f) / g;
          q[(axis + 2) % 3] = -1.0f + (2.0f * b + 1.0f) / g;
          T p;
          p.x = q[0];
          p.y = q[1];
          p.z = q[2];
          cloud.push_back(p);
        }
  sfcnet::SharpFeatureDetection<T> det;
  det.setInputCloud(pcl::make_shared<pcl::PointCloud<T>>(cloud));
  pcl::Indices idx;
  det.filter(idx);
  return idx.size();
}

TEST(SharpFeatureDetection, EveryInstantiatedTypeAgrees) {
  const std::size_t n = sharpCountOnCube<pcl::PointXYZ>();
  EXPECT_GT(n, 0u);
  EXPECT_EQ(sharpCountOnCube<pcl::PointXYZI>(), n);
  EXPECT_EQ(sharpCountOnCube<pcl::PointXYZRGB>(), n);
  EXPECT_EQ(sharpCountOnCube<pcl::PointNormal>(), n);
  EXPECT_EQ(sharpCountOnCube<pcl::PointXYZRGBNormal>(), n);
}

TEST(CppApi, ExceptionsAndRaii) {
  const std::vector<float> pts = {0, 0, 0, 1, 0, 0};
  const sfcnet::rs::Config classic = sfcnet::configFor(sfcnet::Method::Classic);  // the learned method answers even two points
  try {
    sfcnet::detect(pts, classic);
    FAIL() << "two points are too few";
  } catch (const rust::Error& e) {
    EXPECT_NE(std::string(e.what()).find("at least 3"), std::string::npos) << e.what();
  }
  const std::vector<float> ragged = {0, 0, 0, 1};
  EXPECT_THROW(sfcnet::detect(ragged, classic), rust::Error);
  sfcnet::rs::Config bad = sfcnet::defaultConfig();
  bad.passes = 0;
  try {
    sfcnet::detect({0, 0, 0, 1, 0, 0, 0, 1, 0}, bad);
    FAIL() << "0 passes is out of range";
  } catch (const rust::Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("config.passes", 0), 0u) << e.what();
  }
}

TEST(Primitives, CubeEdgesAreSegments) {
  pcl::PointCloud<pcl::PointXYZI> cloud;
  const int g = 40;
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side)
      for (int a = 0; a < g; ++a)
        for (int b = 0; b < g; ++b) {
          float q[3];
          q[axis] = side ? 1.0f : -1.0f;
          q[(axis + 1) % 3] = -1.0f + (2.0f * a + 1.0f) / g;
          q[(axis + 2) % 3] = -1.0f + (2.0f * b + 1.0f) / g;
          pcl::PointXYZI p;
          p.x = q[0];
          p.y = q[1];
          p.z = q[2];
          cloud.push_back(p);
        }
  // The classic detector: on this noise-free grid the learned default consolidates each edge's
  // points into clusters 0.05 apart, farther apart than the extraction's default gap allows.
  std::vector<std::int64_t> assignment;
  const auto prims = sfcnet::extractPrimitives(cloud, sfcnet::configFor(sfcnet::Method::Classic), &assignment);
  std::size_t segments = 0;
  for (const auto& p : prims) segments += p.kind == 0;
  EXPECT_GE(segments, 12u);
  EXPECT_EQ(assignment.size(), cloud.size());
}

TEST(Reconstruction, PoissonMeshOfTheExample) {
  const std::string out = cliDetect("--method classic");  // only the positions are used
  pcl::PointCloud<pcl::PointXYZ> cloud;
  ASSERT_EQ(pcl::io::loadPCDFile(out, cloud), 0);
  const auto oriented = sfcnet::handoffCloud(cloud, 3000);
  ASSERT_EQ(oriented.size(), 3000u);
  const pcl::PolygonMesh mesh = sfcnet::reconstructPoisson(cloud, 7, 3000);
  EXPECT_GT(mesh.polygons.size(), 1000u);
  pcl::PointCloud<pcl::PointXYZ> verts;
  pcl::fromPCLPointCloud2(mesh.cloud, verts);
  float lo = 1e9f, hi = -1e9f;
  for (const auto& v : verts) {
    lo = std::min(lo, v.x);
    hi = std::max(hi, v.x);
  }
  EXPECT_NEAR(hi - lo, 80.0f, 8.0f) << "the mesh spans the 80 mm part";
}

// The detection filter's per-point answers: scores in [0,1], displacements that are exactly
// what the consolidation filter applies, zero where smooth; the same on an exotic type of PCL's
// XYZ list (every type of PCL_XYZ_POINT_TYPES is instantiated).
TEST(SharpFeatureDetection, ScoresAndDisplacementsPerPoint) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  ASSERT_EQ(pcl::io::loadPCDFile(cliDetect("--method classic"), *cloud), 0);  // only the positions are used
  sfcnet::SharpFeatureDetection<pcl::PointXYZ> det;
  det.setInputCloud(cloud);
  pcl::Indices sharp;
  det.filter(sharp);
  ASSERT_EQ(det.getLabels().size(), cloud->size());
  ASSERT_EQ(det.getScores().size(), cloud->size());
  ASSERT_EQ(det.getDisplacements().size(), 3 * cloud->size());
  sfcnet::SharpFeatureConsolidation<pcl::PointXYZ> cons;
  cons.setInputCloud(cloud);
  pcl::PointCloud<pcl::PointXYZ> moved;
  cons.filter(moved);
  ASSERT_EQ(moved.size(), cloud->size());
  std::size_t nsharp = 0, displaced = 0;
  for (std::size_t i = 0; i < cloud->size(); ++i) {
    const float* d = &det.getDisplacements()[3 * i];
    EXPECT_GE(det.getScores()[i], 0.0f);
    EXPECT_LE(det.getScores()[i], 1.0f);
    if (det.getLabels()[i]) {
      ++nsharp;
      displaced += d[0] != 0 || d[1] != 0 || d[2] != 0;
      EXPECT_NEAR(moved[i].x, (*cloud)[i].x + d[0], 1e-5);
      EXPECT_NEAR(moved[i].y, (*cloud)[i].y + d[1], 1e-5);
      EXPECT_NEAR(moved[i].z, (*cloud)[i].z + d[2], 1e-5);
    } else {
      EXPECT_TRUE(d[0] == 0 && d[1] == 0 && d[2] == 0);
    }
  }
  EXPECT_EQ(nsharp, sharp.size());
  EXPECT_GT(displaced, nsharp / 2);
  pcl::PointCloud<pcl::PointWithScale>::Ptr scaled(new pcl::PointCloud<pcl::PointWithScale>);
  for (const auto& p : *cloud) {
    pcl::PointWithScale q;
    q.x = p.x, q.y = p.y, q.z = p.z, q.scale = 1.0f;
    scaled->push_back(q);
  }
  sfcnet::SharpFeatureDetection<pcl::PointWithScale> other;
  other.setInputCloud(scaled);
  pcl::Indices sharp2;
  other.filter(sharp2);
  EXPECT_EQ(sharp2, sharp);
}
