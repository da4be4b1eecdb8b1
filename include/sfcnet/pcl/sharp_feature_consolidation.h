/* sfcnet::SharpFeatureConsolidation: a PCL cloud with its sharp points moved onto their creases. */
#pragma once

#include <pcl/filters/filter.h>

#include "sfcnet/pcl/detector_options.h"

namespace sfcnet {

/// Detects sharp features and moves every sharp point by its predicted displacement onto its
/// crease; all other fields are kept. With setKeepSmooth(false) only the (consolidated) sharp
/// points are output. Organised input keeps its organisation when smooth points are kept
/// (NaN points stay NaN).
template <typename PointT>
class SharpFeatureConsolidation : public pcl::Filter<PointT>, public DetectorOptions {
 protected:
  using pcl::Filter<PointT>::filter_name_;
  using pcl::Filter<PointT>::getClassName;
  using pcl::Filter<PointT>::input_;
  using pcl::Filter<PointT>::indices_;
  using PointCloud = typename pcl::Filter<PointT>::PointCloud;

 public:
  using Ptr = pcl::shared_ptr<SharpFeatureConsolidation<PointT>>;
  using ConstPtr = pcl::shared_ptr<const SharpFeatureConsolidation<PointT>>;

  /// Defaults: every interface's (the learned method with the embedded model, 2 passes), smooth
  /// points kept.
  SharpFeatureConsolidation() : keep_smooth_(true) {
    filter_name_ = "SharpFeatureConsolidation";
  }

  /// Whether smooth points are part of the output.
  void setKeepSmooth(bool keep) { keep_smooth_ = keep; }
  bool getKeepSmooth() const { return keep_smooth_; }

 protected:
  void applyFilter(PointCloud& output) override;

 private:
  bool keep_smooth_;
};

}  // namespace sfcnet

#ifdef PCL_NO_PRECOMPILE
#include "sfcnet/pcl/impl/sharp_feature_consolidation.hpp"
#endif
