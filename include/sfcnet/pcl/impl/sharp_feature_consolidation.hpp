#pragma once

#include <vector>

#include "sfcnet/pcl/impl/run_detection.hpp"
#include "sfcnet/pcl/sharp_feature_consolidation.h"

template <typename PointT>
void sfcnet::SharpFeatureConsolidation<PointT>::applyFilter(PointCloud& output) {
  detail::Answers a;
  if (!detail::runDetection(*input_, *indices_, config_, a, getClassName())) {
    output.clear();
    return;
  }
  const std::vector<std::uint8_t>& labels = a.labels;
  const std::vector<float>& moved = a.moved;
  const bool whole = indices_->size() == input_->size();
  if (keep_smooth_ && whole) {
    // Same size and order as the input (organisation kept); only sharp points move.
    output = *input_;
    for (std::size_t j = 0; j < indices_->size(); ++j) {
      if (!labels[j]) continue;
      PointT& p = output[(*indices_)[j]];
      p.x = moved[3 * j];
      p.y = moved[3 * j + 1];
      p.z = moved[3 * j + 2];
    }
    return;
  }
  output.clear();
  output.header = input_->header;
  output.sensor_origin_ = input_->sensor_origin_;
  output.sensor_orientation_ = input_->sensor_orientation_;
  for (std::size_t j = 0; j < indices_->size(); ++j) {
    const PointT& src = (*input_)[(*indices_)[j]];
    if (!pcl::isFinite(src) || (!keep_smooth_ && !labels[j])) continue;
    PointT p = src;
    if (labels[j]) {
      p.x = moved[3 * j];
      p.y = moved[3 * j + 1];
      p.z = moved[3 * j + 2];
    }
    output.push_back(p);
  }
  output.width = static_cast<std::uint32_t>(output.size());
  output.height = 1;
  output.is_dense = true;
}

#define PCL_INSTANTIATE_SharpFeatureConsolidation(T) template class sfcnet::SharpFeatureConsolidation<T>;
