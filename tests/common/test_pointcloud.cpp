#include <gtest/gtest.h>

#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <cmath>
#include <fstream>

#include "foothold/common/pcl_conversions.hpp"
#include "foothold/common/pointcloud.hpp"
#include "foothold/common/validate.hpp"

namespace foothold {
namespace {

PointCloud labelled_cloud() {
  PointCloud cloud;
  cloud.utime = 123;
  cloud.add_channel("intensity");
  cloud.add_channel("label");
  for (int i = 0; i < 500; ++i) {
    cloud.push_back(Eigen::Vector3f(0.01f * i, std::sin(0.1f * i), 0.5f), {float(i), float(i % 3)});
  }
  return cloud;
}

TEST(PointCloud, LcmRoundTripKeepsChannels) {
  const PointCloud cloud = labelled_cloud();
  const bot_core::pointcloud_t msg = to_lcm(cloud, 7);
  EXPECT_EQ(msg.n_points, 500);
  EXPECT_EQ(msg.n_channels, 2);
  const PointCloud back = from_lcm(msg);
  ASSERT_EQ(back.size(), cloud.size());
  EXPECT_EQ(back.points[321], cloud.points[321]);
  ASSERT_NE(back.channel("label"), nullptr);
  EXPECT_EQ((*back.channel("label"))[5], 2.0f);
  EXPECT_EQ(back.utime, 123);
}

TEST(PointCloud, InvalidMessagesAreRejected) {
  bot_core::pointcloud_t msg = to_lcm(labelled_cloud());
  bot_core::pointcloud_t nan = msg;
  nan.points[10][1] = std::nanf("");
  EXPECT_THROW(from_lcm(nan), InvalidInput);
  bot_core::pointcloud_t short_channel = msg;
  short_channel.channels[1].resize(20);
  EXPECT_THROW(from_lcm(short_channel), InvalidInput);
  EXPECT_THROW(from_lcm(msg, /*max_points=*/100), InvalidInput);
}

class PcdFormats : public ::testing::TestWithParam<int> {};

TEST_P(PcdFormats, ReadsAnyEncodingWithExtraFields) {
  // A PCL-written cloud with an extra field, in ascii (0), binary (1), binary_compressed (2).
  pcl::PointCloud<pcl::PointXYZI> pcl_cloud;
  for (int i = 0; i < 200; ++i) {
    pcl::PointXYZI p;
    p.x = 0.5f * i;
    p.y = -0.25f * i;
    p.z = 1.0f;
    p.intensity = static_cast<float>(i);
    pcl_cloud.push_back(p);
  }
  pcl::PointXYZI missing;
  missing.x = missing.y = missing.z = std::nanf("");
  missing.intensity = 0;
  pcl_cloud.push_back(missing);
  pcl_cloud.is_dense = false;
  const std::string path = ::testing::TempDir() + "/foothold_pcd_" + std::to_string(GetParam()) + ".pcd";
  pcl::PCDWriter writer;
  if (GetParam() == 0) writer.writeASCII(path, pcl_cloud);
  if (GetParam() == 1) writer.writeBinary(path, pcl_cloud);
  if (GetParam() == 2) writer.writeBinaryCompressed(path, pcl_cloud);

  const PointCloud cloud = read_pcd(path);
  ASSERT_EQ(cloud.size(), 200u);  // the NaN point is skipped
  EXPECT_FLOAT_EQ(cloud.points[10].x(), 5.0f);
  ASSERT_NE(cloud.channel("intensity"), nullptr);
  EXPECT_FLOAT_EQ((*cloud.channel("intensity"))[199], 199.0f);
}

INSTANTIATE_TEST_SUITE_P(Encodings, PcdFormats, ::testing::Values(0, 1, 2));

TEST(PointCloud, WritePcdRoundTripAndErrorsNameTheFile) {
  const std::string path = ::testing::TempDir() + "/foothold_written.pcd";
  write_pcd(path, labelled_cloud());
  const PointCloud back = read_pcd(path);
  EXPECT_EQ(back.size(), 500u);
  EXPECT_EQ(back.channel_names, (std::vector<std::string>{"intensity", "label"}));

  const std::string no_z = ::testing::TempDir() + "/foothold_no_z.pcd";
  std::ofstream(no_z) << "VERSION .7\nFIELDS x y\nSIZE 4 4\nTYPE F F\nCOUNT 1 1\nWIDTH 1\nHEIGHT 1\n"
                         "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 1\nDATA ascii\n1 2\n";
  try {
    read_pcd(no_z);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(no_z), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("'z'"), std::string::npos);
  }
  EXPECT_THROW(read_pcd("/nonexistent.pcd"), std::runtime_error);
}

TEST(PointCloud, RealTerrainCloudAndPclConversion) {
  const PointCloud cloud = read_pcd(std::string(FOOTHOLD_TEST_DATA_DIR) + "/real/terrain_med.pcd");
  EXPECT_EQ(cloud.size(), 68913u);
  auto pcl_cloud = to_pcl(cloud);
  EXPECT_EQ(pcl_cloud->size(), cloud.size());
  EXPECT_EQ(from_pcl(*pcl_cloud).points[1000], cloud.points[1000]);
}

}  // namespace
}  // namespace foothold
