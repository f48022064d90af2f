#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include "foothold/common/config.hpp"

namespace foothold {
namespace {

const char* kYaml = R"(# a service config
filter:
  angle_deg: 10.0
  max_range_m: 30
  name: "eq22"
  enabled: true
  extrinsics: [0.1, 0.2, 0.3]
bad_number: ten
boxes:
  - {size: [1, 2, 3]}
  - {size: [4, 5]}
)";

TEST(Config, TypedAccessAndDefaults) {
  Config config = Config::parse(kYaml, "lidar_filter.yaml");
  EXPECT_DOUBLE_EQ(config.get<double>("filter.angle_deg"), 10.0);
  EXPECT_EQ(config.get<int>("filter.max_range_m"), 30);
  EXPECT_EQ(config.get<std::string>("filter.name"), "eq22");
  EXPECT_TRUE(config.get<bool>("filter.enabled"));
  EXPECT_DOUBLE_EQ(config.get<double>("filter.missing_key", 2.5), 2.5);
  EXPECT_EQ(config.get_vector("filter.extrinsics", 3)[2], 0.3);
  EXPECT_TRUE(config.has("filter"));
  EXPECT_FALSE(config.has("filter.nope"));
  EXPECT_DOUBLE_EQ(config.child("filter").get<double>("angle_deg"), 10.0);
}

TEST(Config, MissingKeyNamesFileAndKey) {
  Config config = Config::parse(kYaml, "lidar_filter.yaml");
  try {
    config.get<double>("filter.angle_rad");
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("lidar_filter.yaml:"), std::string::npos) << what;
    EXPECT_NE(what.find("'filter.angle_rad'"), std::string::npos) << what;
    EXPECT_NE(what.find("missing"), std::string::npos) << what;
  }
}

TEST(Config, WrongTypeNamesLineAndValue) {
  Config config = Config::parse(kYaml, "lidar_filter.yaml");
  try {
    config.get<double>("bad_number");
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("lidar_filter.yaml:8:"), std::string::npos) << what;
    EXPECT_NE(what.find("expected a number, got \"ten\""), std::string::npos) << what;
  }
  // A present key of the wrong type is an error even with a fallback.
  EXPECT_THROW(config.get<double>("bad_number", 1.0), ConfigError);
}

TEST(Config, ListElementsCarryTheirPathInMessages) {
  Config config = Config::parse(kYaml, "course.yaml");
  auto boxes = config.list("boxes");
  ASSERT_EQ(boxes.size(), 2u);
  EXPECT_EQ(boxes[0].get_vector("size", 3)[1], 2.0);
  try {
    boxes[1].get_vector("size", 3);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("course.yaml:11:"), std::string::npos) << what;
    EXPECT_NE(what.find("'boxes[1].size'"), std::string::npos) << what;
    EXPECT_NE(what.find("list of 2"), std::string::npos) << what;
  }
}

TEST(Config, SyntaxErrorsAndUnreadableFiles) {
  try {
    Config::parse("a: [1, 2\nb: 3\n", "broken.yaml");
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("broken.yaml:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("syntax"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Config::load("/nonexistent/foothold.yaml"), ConfigError);
}

TEST(Config, LoadsFromFile) {
  const std::string path = ::testing::TempDir() + "/foothold_config_test.yaml";
  std::ofstream(path) << "rate_hz: 40\n";
  EXPECT_EQ(Config::load(path).get<int>("rate_hz"), 40);
  std::remove(path.c_str());
}

}  // namespace
}  // namespace foothold
