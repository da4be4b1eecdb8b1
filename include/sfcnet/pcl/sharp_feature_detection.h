/* sfcnet::SharpFeatureDetection: the indices of the sharp points of a PCL cloud. */
#pragma once

#include <pcl/filters/filter_indices.h>

#include <cstdint>
#include <vector>

#include "sfcnet/sfcnet.h"

namespace sfcnet {

/// Detects sharp features (creases and corners) and returns the indices of the sharp points;
/// with setNegative(true), those of the smooth ones. Points with a NaN coordinate are never
/// sharp (and never returned), as PCL users expect of organised clouds. Removed indices are
/// supported (the complement of the output among the input indices).
///
/// \code
/// sfcnet::SharpFeatureDetection<pcl::PointXYZ> det;
/// det.setInputCloud(cloud);
/// pcl::Indices sharp;
/// det.filter(sharp);
/// \endcode
template <typename PointT>
class SharpFeatureDetection : public pcl::FilterIndices<PointT> {
 protected:
  using pcl::FilterIndices<PointT>::filter_name_;
  using pcl::FilterIndices<PointT>::getClassName;
  using pcl::FilterIndices<PointT>::input_;
  using pcl::FilterIndices<PointT>::indices_;
  using pcl::FilterIndices<PointT>::negative_;
  using pcl::FilterIndices<PointT>::extract_removed_indices_;
  using pcl::FilterIndices<PointT>::removed_indices_;

 public:
  using Ptr = pcl::shared_ptr<SharpFeatureDetection<PointT>>;
  using ConstPtr = pcl::shared_ptr<const SharpFeatureDetection<PointT>>;

  /// Defaults: every interface's (the learned method with the embedded model, 3 passes).
  explicit SharpFeatureDetection(bool extract_removed_indices = false)
      : pcl::FilterIndices<PointT>(extract_removed_indices), params_(defaults()) {
    filter_name_ = "SharpFeatureDetection";
  }

  /// Neighbours per point (≥ 3).
  void setKSearch(int k) { params_.k = static_cast<std::uint32_t>(k); }
  int getKSearch() const { return static_cast<int>(params_.k); }
  /// Fixed sharpness threshold in [0,1]; a negative value selects the adaptive threshold.
  void setThreshold(float t) { params_.threshold = t; }
  float getThreshold() const { return params_.threshold; }
  /// Detection method (default SFCNET_METHOD_LEARNED, as every interface).
  void setMethod(sfcnet_method m) { params_.method = static_cast<std::uint32_t>(m); }
  sfcnet_method getMethod() const { return static_cast<sfcnet_method>(params_.method); }
  /// Test-time passes of the learned detector (1 to 16, default 3; 1 is the plain network; N passes, up to N times the time).
  void setPasses(int n) { params_.passes = static_cast<std::uint32_t>(n); }
  int getPasses() const { return static_cast<int>(params_.passes); }
  /// Learned detector: clouds of more points are subsampled for the network as if only `n` had
  /// been drawn, its training density (-1, the default: the model's mean training cloud size;
  /// 0: every occupied voxel). Every point is still labelled.
  void setThin(long long n) { params_.thin = static_cast<std::int64_t>(n); }
  long long getThin() const { return static_cast<long long>(params_.thin); }
  /// Learned detector: re-decide each label as the distance test it is defined by, against the
  /// crease lines of the consolidated points (default true; false: the network's probability).
  void setRefine(bool on) { params_.refine = on ? 1 : 0; }
  bool getRefine() const { return params_.refine != 0; }
  /// All parameters at once.
  const sfcnet_params& getParams() const { return params_; }
  void setParams(const sfcnet_params& p) { params_ = p; }

  /// The last filter() call's answer for every point of the input cloud (points outside the
  /// filter's indices, and NaN points, are 0): 1 sharp, 0 smooth.
  const std::vector<std::uint8_t>& getLabels() const { return labels_; }
  /// Sharpness scores in [0,1], one per input point.
  const std::vector<float>& getScores() const { return scores_; }
  /// Displacements onto the crease, 3 floats per input point (input units; zero when smooth).
  const std::vector<float>& getDisplacements() const { return displacements_; }

 protected:
  void applyFilter(pcl::Indices& indices) override;

 private:
  static sfcnet_params defaults() {
    sfcnet_params p;
    sfcnet_params_default(&p);
    return p;
  }
  sfcnet_params params_;
  std::vector<std::uint8_t> labels_;
  std::vector<float> scores_;
  std::vector<float> displacements_;
};

}  // namespace sfcnet

#ifdef PCL_NO_PRECOMPILE
#include "sfcnet/pcl/impl/sharp_feature_detection.hpp"
#endif
