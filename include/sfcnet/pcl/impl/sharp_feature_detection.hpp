#pragma once

#include <vector>

#include "sfcnet/pcl/sharp_feature_detection.h"
#include "sfcnet/pcl/impl/run_detection.hpp"

template <typename PointT>
void sfcnet::SharpFeatureDetection<PointT>::applyFilter(pcl::Indices& indices) {
  indices.clear();
  removed_indices_->clear();
  std::vector<std::uint8_t> labels;
  std::vector<float> moved;
  if (!detail::runDetection(*input_, *indices_, params_, labels, moved, getClassName())) return;
  for (std::size_t j = 0; j < indices_->size(); ++j) {
    const bool sharp = labels[j] != 0;
    const bool finite = pcl::isFinite((*input_)[(*indices_)[j]]);
    const bool keep = finite && (negative_ ? !sharp : sharp);
    if (keep)
      indices.push_back((*indices_)[j]);
    else if (extract_removed_indices_)
      removed_indices_->push_back((*indices_)[j]);
  }
}

#define PCL_INSTANTIATE_SharpFeatureDetection(T) template class sfcnet::SharpFeatureDetection<T>;
