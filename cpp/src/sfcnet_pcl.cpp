// Explicit instantiation of sfcnet's PCL filters for the common point types (PCL's own
// convention: users of other types define PCL_NO_PRECOMPILE and include the headers).
#include <pcl/impl/instantiate.hpp>
#include <pcl/point_types.h>

#include "sfcnet/pcl/impl/sharp_feature_consolidation.hpp"
#include "sfcnet/pcl/impl/sharp_feature_detection.hpp"

#define SFCNET_PCL_POINT_TYPES (pcl::PointXYZ)(pcl::PointXYZI)(pcl::PointXYZRGB)(pcl::PointNormal)(pcl::PointXYZRGBNormal)

PCL_INSTANTIATE(SharpFeatureDetection, SFCNET_PCL_POINT_TYPES)
PCL_INSTANTIATE(SharpFeatureConsolidation, SFCNET_PCL_POINT_TYPES)
