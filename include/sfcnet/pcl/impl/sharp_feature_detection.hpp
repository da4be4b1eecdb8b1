#pragma once

#include <vector>

#include "sfcnet/pcl/sharp_feature_detection.h"
#include "sfcnet/pcl/impl/run_detection.hpp"

template <typename PointT>
void sfcnet::SharpFeatureDetection<PointT>::applyFilter(pcl::Indices& indices) {
  indices.clear();
  removed_indices_->clear();
  const std::size_t n = input_->size();
  labels_.assign(n, 0);
  scores_.assign(n, 0.0f);
  displacements_.assign(3 * n, 0.0f);
  detail::Answers a;
  if (!detail::runDetection(*input_, *indices_, config_, a, getClassName())) return;
  for (std::size_t j = 0; j < indices_->size(); ++j) {
    const auto i = static_cast<std::size_t>((*indices_)[j]);
    labels_[i] = a.labels[j];
    scores_[i] = a.scores[j];
    for (int c = 0; c < 3; ++c) displacements_[3 * i + c] = a.displacements[3 * j + c];
  }
  for (std::size_t j = 0; j < indices_->size(); ++j) {
    const bool sharp = a.labels[j] != 0;
    const bool finite = pcl::isFinite((*input_)[(*indices_)[j]]);
    const bool keep = finite && (negative_ ? !sharp : sharp);
    if (keep)
      indices.push_back((*indices_)[j]);
    else if (extract_removed_indices_)
      removed_indices_->push_back((*indices_)[j]);
  }
}

#define PCL_INSTANTIATE_SharpFeatureDetection(T) template class sfcnet::SharpFeatureDetection<T>;
