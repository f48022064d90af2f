// common's PCL-free PCD reader (foothold_common_cloud), which the terrain-segmentation one-shot
// uses so that it does not load PCL: against what PCL itself reads, on the real cloud in every
// encoding PCL writes, and on clouds with extra fields of every type.
#include <gtest/gtest.h>

#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <foothold/common/pointcloud.hpp>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

namespace foothold {
namespace {

const std::string kTerrainMed = std::string(FOOTHOLD_TEST_DATA_DIR) + "/real/terrain_med.pcd";

enum Encoding { kAscii = 0, kBinary = 1, kCompressed = 2 };
const char* const kEncodingNames[] = {"ascii", "binary", "binary_compressed"};

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("foothold_pcd_" + std::to_string(getpid()) + "_" + name)).string();
}

void write_with_pcl(const std::string& path, const pcl::PCLPointCloud2& blob, int encoding) {
  pcl::PCDWriter writer;
  int status = 0;
  if (encoding == kAscii) status = writer.writeASCII(path, blob, Eigen::Vector4f::Zero(), Eigen::Quaternionf::Identity(), 9);
  if (encoding == kBinary) status = writer.writeBinary(path, blob);
  if (encoding == kCompressed) status = writer.writeBinaryCompressed(path, blob);
  ASSERT_EQ(status, 0) << path;
}

// What PCL reads for x y z, dropping non-finite points as read_pcd does.
std::vector<Eigen::Vector3f> pcl_points(const std::string& path) {
  pcl::PointCloud<pcl::PointXYZ> cloud;
  EXPECT_EQ(pcl::io::loadPCDFile(path, cloud), 0) << path;
  std::vector<Eigen::Vector3f> points;
  for (const auto& p : cloud.points) {
    if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)) points.emplace_back(p.x, p.y, p.z);
  }
  return points;
}

void expect_same_points(const std::vector<Eigen::Vector3f>& ours, const std::vector<Eigen::Vector3f>& theirs) {
  ASSERT_EQ(ours.size(), theirs.size());
  std::size_t differing = 0;
  for (std::size_t i = 0; i < ours.size(); ++i) differing += ours[i] != theirs[i];
  EXPECT_EQ(differing, 0u) << "points that differ from PCL's, bit for bit";
}

class RealCloud : public ::testing::TestWithParam<int> {};

TEST_P(RealCloud, ReadsTerrainMedAsPclDoes) {
  // terrain_med.pcd is binary; PCL rewrites it in the encoding under test.
  pcl::PCLPointCloud2 blob;
  ASSERT_EQ(pcl::io::loadPCDFile(kTerrainMed, blob), 0);
  std::string path = kTerrainMed;
  if (GetParam() != kBinary) {
    path = temp_path(std::string("terrain_med_") + kEncodingNames[GetParam()] + ".pcd");
    write_with_pcl(path, blob, GetParam());
  }
  const PointCloud ours = read_pcd(path);
  EXPECT_EQ(ours.size(), 68913u);
  expect_same_points(ours.points, pcl_points(path));
  if (path != kTerrainMed) std::filesystem::remove(path);
}

INSTANTIATE_TEST_SUITE_P(Encodings, RealCloud, ::testing::Values(kAscii, kBinary, kCompressed),
                         [](const auto& info) { return std::string(kEncodingNames[info.param]); });

// Fields of every PCD type and a COUNT of 3, in a layout PCL builds itself (with padding).
struct Mixed {
  PCL_ADD_POINT4D;  // x y z and a padding float
  float intensity;
  uint16_t ring;
  int8_t flags;
  int32_t label;
  double stamp;
  float normal[3];
  PCL_MAKE_ALIGNED_OPERATOR_NEW
} EIGEN_ALIGN16;

}  // namespace
}  // namespace foothold

POINT_CLOUD_REGISTER_POINT_STRUCT(foothold::Mixed,
                                  (float, x, x)(float, y, y)(float, z, z)(float, intensity, intensity)(
                                      uint16_t, ring, ring)(int8_t, flags, flags)(int32_t, label, label)(
                                      double, stamp, stamp)(float[3], normal, normal))

namespace foothold {
namespace {

class ExtraFields : public ::testing::TestWithParam<int> {};

TEST_P(ExtraFields, BecomeChannelsWithTheirValues) {
  pcl::PointCloud<Mixed> cloud;
  for (int i = 0; i < 1500; ++i) {
    Mixed p;
    p.x = 0.25f * i;
    p.y = -0.5f * i;
    p.z = 1.0f + 0.125f * (i % 7);
    p.intensity = 0.5f * i;
    p.ring = static_cast<uint16_t>(i % 32);
    p.flags = static_cast<int8_t>(-(i % 100));
    p.label = -1000 * i;
    p.stamp = 1000.5 + 0.25 * i;  // exact in the 9 digits PCL writes as ascii
    p.normal[0] = 0.0f;
    p.normal[1] = 0.0f;
    p.normal[2] = static_cast<float>(i % 2);
    cloud.push_back(p);
  }
  cloud[700].x = std::numeric_limits<float>::quiet_NaN();  // a missing return: dropped
  cloud.is_dense = false;
  pcl::PCLPointCloud2 blob;
  pcl::toPCLPointCloud2(cloud, blob);
  const std::string path = temp_path(std::string("mixed_") + kEncodingNames[GetParam()] + ".pcd");
  write_with_pcl(path, blob, GetParam());

  const PointCloud ours = read_pcd(path);
  ASSERT_EQ(ours.size(), 1499u);
  expect_same_points(ours.points, pcl_points(path));
  EXPECT_EQ(ours.channel_names, (std::vector<std::string>{"intensity", "ring", "flags", "label", "stamp", "normal"}));
  for (std::size_t k = 0; k < ours.size(); k += 37) {
    const int i = static_cast<int>(k < 700 ? k : k + 1);
    EXPECT_EQ((*ours.channel("intensity"))[k], 0.5f * i);
    EXPECT_EQ((*ours.channel("ring"))[k], static_cast<float>(i % 32));
    EXPECT_EQ((*ours.channel("flags"))[k], static_cast<float>(-(i % 100)));
    EXPECT_EQ((*ours.channel("label"))[k], static_cast<float>(-1000 * i));
    EXPECT_EQ((*ours.channel("stamp"))[k], static_cast<float>(1000.5 + 0.25 * i));
    EXPECT_EQ((*ours.channel("normal"))[k], 0.0f) << "the first element of a COUNT 3 field";
  }
  std::filesystem::remove(path);
}

INSTANTIATE_TEST_SUITE_P(Encodings, ExtraFields, ::testing::Values(kAscii, kBinary, kCompressed),
                         [](const auto& info) { return std::string(kEncodingNames[info.param]); });

TEST(PcdWriter, WritesWhatPclReads) {
  PointCloud cloud = read_pcd(kTerrainMed);
  std::vector<float>& label = cloud.add_channel("label");
  for (std::size_t i = 0; i < label.size(); ++i) label[i] = static_cast<float>(i % 5);
  const std::string path = temp_path("written.pcd");
  write_pcd(path, cloud);
  expect_same_points(cloud.points, pcl_points(path));
  pcl::PCLPointCloud2 blob;
  ASSERT_EQ(pcl::io::loadPCDFile(path, blob), 0);
  ASSERT_EQ(blob.fields.size(), 4u);
  EXPECT_EQ(blob.fields[3].name, "label");
  float value = 0;
  std::memcpy(&value, &blob.data[1234 * blob.point_step + blob.fields[3].offset], 4);
  EXPECT_EQ(value, 1234 % 5);
  EXPECT_EQ(read_pcd(path).channel_names, std::vector<std::string>{"label"});
  std::filesystem::remove(path);
}

void expect_error_naming(const std::string& path, const std::string& detail) {
  try {
    read_pcd(path);
    ADD_FAILURE() << path << " was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(detail), std::string::npos) << e.what();
  }
}

TEST(PcdReader, DamagedFilesGiveAnErrorNamingTheFile) {
  std::ifstream in(kTerrainMed, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string truncated = temp_path("truncated.pcd");
  std::ofstream(truncated, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  expect_error_naming(truncated, "shorter than its header declares");

  pcl::PCLPointCloud2 blob;
  ASSERT_EQ(pcl::io::loadPCDFile(kTerrainMed, blob), 0);
  const std::string compressed = temp_path("compressed.pcd");
  write_with_pcl(compressed, blob, kCompressed);
  std::string packed;
  {
    std::ifstream file(compressed, std::ios::binary);
    packed.assign((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  }
  const std::size_t data = packed.find("DATA binary_compressed\n") + 23;
  std::string corrupt = packed;
  for (std::size_t i = data + 8; i < corrupt.size(); i += 97) corrupt[i] = static_cast<char>(0xff);
  std::ofstream(compressed, std::ios::binary | std::ios::trunc) << corrupt;
  expect_error_naming(compressed, "corrupt");

  const std::string garbage = temp_path("garbage.pcd");
  std::ofstream(garbage) << "this is not a point cloud\n";
  expect_error_naming(garbage, "not a PCD file");

  const std::string bad_type = temp_path("bad_type.pcd");
  std::ofstream(bad_type) << "VERSION .7\nFIELDS x y z\nSIZE 4 4 3\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT 1\n"
                             "POINTS 1\nDATA ascii\n1 2 3\n";
  expect_error_naming(bad_type, "field 'z'");

  const std::string huge = temp_path("huge.pcd");
  std::ofstream(huge) << "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 4000000000\nHEIGHT 1\n"
                         "POINTS 4000000000\nDATA binary\n0123456789";
  expect_error_naming(huge, "shorter than its header declares");
  for (const std::string& path : {truncated, compressed, garbage, bad_type, huge}) std::filesystem::remove(path);
}

}  // namespace
}  // namespace foothold
