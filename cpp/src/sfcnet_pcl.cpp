// Explicit instantiation of sfcnet's PCL filters for every point type of PCL's own XYZ list
// (PCL_XYZ_POINT_TYPES, as PCL's filters are instantiated; users of other types define
// PCL_NO_PRECOMPILE and include the headers).
#include <pcl/impl/instantiate.hpp>
#include <pcl/point_types.h>

#include "sfcnet/pcl/impl/sharp_feature_consolidation.hpp"
#include "sfcnet/pcl/impl/sharp_feature_detection.hpp"

PCL_INSTANTIATE(SharpFeatureDetection, PCL_XYZ_POINT_TYPES)
PCL_INSTANTIATE(SharpFeatureConsolidation, PCL_XYZ_POINT_TYPES)
