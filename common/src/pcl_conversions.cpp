#include "foothold/common/pcl_conversions.hpp"

namespace foothold {

pcl::PointCloud<pcl::PointXYZ>::Ptr to_pcl(const PointCloud& cloud) {
  auto out = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  out->points.resize(cloud.points.size());
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    out->points[i].x = cloud.points[i].x();
    out->points[i].y = cloud.points[i].y();
    out->points[i].z = cloud.points[i].z();
  }
  out->width = static_cast<uint32_t>(cloud.points.size());
  out->height = 1;
  out->is_dense = true;
  return out;
}

PointCloud from_pcl(const pcl::PointCloud<pcl::PointXYZ>& cloud) {
  PointCloud out;
  out.points.reserve(cloud.size());
  for (const auto& p : cloud.points) out.points.emplace_back(p.x, p.y, p.z);
  return out;
}

}  // namespace foothold
