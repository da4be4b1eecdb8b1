/* sfcnet::SharpFeatureDetection: the indices of the sharp points of a PCL cloud. */
#pragma once

#include <pcl/filters/filter_indices.h>

#include <cstdint>
#include <vector>

#include "sfcnet/pcl/detector_options.h"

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
class SharpFeatureDetection : public pcl::FilterIndices<PointT>, public DetectorOptions {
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

  /// Defaults: every interface's (the learned method with the embedded model, 2 passes).
  explicit SharpFeatureDetection(bool extract_removed_indices = false)
      : pcl::FilterIndices<PointT>(extract_removed_indices) {
    filter_name_ = "SharpFeatureDetection";
  }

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
  std::vector<std::uint8_t> labels_;
  std::vector<float> scores_;
  std::vector<float> displacements_;
};

}  // namespace sfcnet

#ifdef PCL_NO_PRECOMPILE
#include "sfcnet/pcl/impl/sharp_feature_detection.hpp"
#endif
