// PointCloud <-> pcl::PointCloud<pcl::PointXYZ>. Include only where PCL is needed.
#pragma once

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "foothold/common/pointcloud.hpp"

namespace foothold {

pcl::PointCloud<pcl::PointXYZ>::Ptr to_pcl(const PointCloud& cloud);
/// Channels are not carried by PointXYZ and stay empty.
PointCloud from_pcl(const pcl::PointCloud<pcl::PointXYZ>& cloud);

}  // namespace foothold
