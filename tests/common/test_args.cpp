#include <gtest/gtest.h>

#include <stdexcept>

#include "foothold/common/args.hpp"

namespace foothold {
namespace {

Args parse(std::vector<std::string> words) {
  std::vector<char*> argv;
  static std::string program = "tool";
  argv.push_back(program.data());
  for (auto& w : words) argv.push_back(w.data());
  return Args(static_cast<int>(argv.size()), argv.data(), {"--input", "--sweep-at", "--frames"},
              {"--keep-rejected"});
}

TEST(Args, OptionsFlagsAndNumbers) {
  Args args = parse({"--input", "raw.lcmlog", "--keep-rejected", "--sweep-at=1.5,-2,90", "--frames", "12"});
  EXPECT_EQ(args.get("--input").value(), "raw.lcmlog");
  EXPECT_TRUE(args.has("--keep-rejected"));
  EXPECT_EQ(args.get_doubles("--sweep-at", 3), (std::vector<double>{1.5, -2, 90}));
  EXPECT_EQ(args.get_int("--frames", 0), 12);
  EXPECT_EQ(args.get("--output", "default.pcd"), "default.pcd");
}

TEST(Args, ErrorsNameTheOption) {
  EXPECT_THROW(parse({"--bogus"}), std::invalid_argument);
  EXPECT_THROW(parse({"--input"}), std::invalid_argument);
  EXPECT_THROW(parse({"stray"}), std::invalid_argument);
  EXPECT_THROW(parse({"--frames", "1.5"}).get_int("--frames", 0), std::invalid_argument);
  try {
    parse({"--sweep-at", "1,2"}).get_doubles("--sweep-at", 3);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--sweep-at"), std::string::npos);
  }
}

}  // namespace
}  // namespace foothold
