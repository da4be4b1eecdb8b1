/* sfcnet::SharpFeatureConsolidation: a PCL cloud with its sharp points moved onto their creases. */
#pragma once

#include <pcl/filters/filter.h>

#include "sfcnet/sfcnet.h"

namespace sfcnet {

/// Detects sharp features and moves every sharp point by its predicted displacement onto its
/// crease; all other fields are kept. With setKeepSmooth(false) only the (consolidated) sharp
/// points are output. Organised input keeps its organisation when smooth points are kept
/// (NaN points stay NaN).
template <typename PointT>
class SharpFeatureConsolidation : public pcl::Filter<PointT> {
 protected:
  using pcl::Filter<PointT>::filter_name_;
  using pcl::Filter<PointT>::getClassName;
  using pcl::Filter<PointT>::input_;
  using pcl::Filter<PointT>::indices_;
  using PointCloud = typename pcl::Filter<PointT>::PointCloud;

 public:
  using Ptr = pcl::shared_ptr<SharpFeatureConsolidation<PointT>>;
  using ConstPtr = pcl::shared_ptr<const SharpFeatureConsolidation<PointT>>;

  /// Defaults: every interface's (the learned method with the embedded model, 3 passes), smooth
  /// points kept.
  SharpFeatureConsolidation() : keep_smooth_(true) {
    sfcnet_params_default(&params_);
    filter_name_ = "SharpFeatureConsolidation";
  }

  void setKSearch(int k) { params_.k = static_cast<std::uint32_t>(k); }
  int getKSearch() const { return static_cast<int>(params_.k); }
  /// Fixed sharpness threshold in [0,1]; negative selects the adaptive threshold.
  void setThreshold(float t) { params_.threshold = t; }
  float getThreshold() const { return params_.threshold; }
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
  /// Whether smooth points are part of the output.
  void setKeepSmooth(bool keep) { keep_smooth_ = keep; }
  bool getKeepSmooth() const { return keep_smooth_; }
  const sfcnet_params& getParams() const { return params_; }
  void setParams(const sfcnet_params& p) { params_ = p; }

 protected:
  void applyFilter(PointCloud& output) override;

 private:
  sfcnet_params params_;
  bool keep_smooth_;
};

}  // namespace sfcnet

#ifdef PCL_NO_PRECOMPILE
#include "sfcnet/pcl/impl/sharp_feature_consolidation.hpp"
#endif
