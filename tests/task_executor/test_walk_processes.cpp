// The real walking chain as separate processes over LCM (own network namespace), no mocks:
// atlas-sim, multisense-sim, atlas-bridge, lidar-filter, terrain-segmentation,
// footstep-planner and task-executor on the flat course. Mid-walk the planner is frozen
// (SIGSTOP): the re-plan misses its deadline, the robot keeps walking the queued plan, and
// once the planner thaws the executor commits plans again.
#include <gtest/gtest.h>

#include <foothold/atlas_behavior_state_t.hpp>
#include <foothold/atlas_step_feedback_t.hpp>
#include <foothold/replan_latency_t.hpp>

#include <csignal>
#include <memory>

#include "foothold/common/lcm_node.hpp"
#include "foothold/common/time.hpp"
#include "process.hpp"

namespace foothold {
namespace {

using testing::foothold_bin;
using testing::LoggedService;

const std::string kConfig = std::string(FOOTHOLD_SOURCE_DIR) + "/config";
const std::string kFlat = kConfig + "/terrain/flat.yaml";

class WalkingChain : public ::testing::Test {
 protected:
  void SetUp() override {
    node_.subscribe<foothold::replan_latency_t>("REPLAN_LATENCY", [this](const foothold::replan_latency_t& m, const Received&) {
      if (m.outcome == foothold::replan_latency_t::OUTCOME_COMMITTED) ++committed_;
      if (m.outcome == foothold::replan_latency_t::OUTCOME_MISSED_DEADLINE) ++missed_;
      if (m.outcome == foothold::replan_latency_t::OUTCOME_COMMITTED && m.n_steps >= 3) ++committed_long_;
    });
    node_.subscribe<foothold::atlas_step_feedback_t>("ATLAS_STEP_FEEDBACK", [this](const foothold::atlas_step_feedback_t& m, const Received&) {
      if (m.event == foothold::atlas_step_feedback_t::EVENT_TOUCHDOWN && m.event_step_index != last_touchdown_index_) {
        last_touchdown_index_ = m.event_step_index;
        ++touchdowns_;
      }
    });
    node_.subscribe<foothold::atlas_behavior_state_t>("ATLAS_BEHAVIOR_STATE", [this](const foothold::atlas_behavior_state_t& m, const Received&) {
      falls_ = m.fall_count;
      fall_reason_ = m.fall_reason;
    });
    const std::string dir = ::testing::TempDir();
    auto start = [&](const std::string& name, std::vector<std::string> args) {
      args.insert(args.begin(), foothold_bin(name));
      services_.push_back(std::make_unique<LoggedService>(args, dir + "/walk_" + name + ".log"));
    };
    // 1.6 s steps (0.4 s transfer, 1.2 s swing), as the flat-course demo test walks.
    start("atlas-sim", {"--terrain", kFlat, "--config", kConfig + "/atlas_sim.yaml"});
    start("multisense-sim", {"--terrain", kFlat, "--config", kConfig + "/walking/multisense_lidar.yaml"});
    start("atlas-bridge", {"--config", kConfig + "/atlas_bridge.yaml", "--swing-s", "1.2", "--transfer-s", "0.4"});
    start("lidar-filter", {});
    start("terrain-segmentation", {"--config", kConfig + "/walking/terrain_segmentation.yaml"});
    planner_ = std::make_unique<testing::ChildProcess>(std::vector<std::string>{foothold_bin("footstep-planner")},
                                                       dir + "/walk_footstep-planner.log");
    start("task-executor", {"--terrain", kFlat, "--cloud", "lidar", "--sequence", "continuous_walking"});
  }

  void TearDown() override {
    planner_->signal(SIGCONT);
    services_.clear();
  }

  template <class Done>
  bool spin_until(Done done, double timeout_s) {
    Stopwatch watch;
    while (watch.elapsed_s() < timeout_s) {
      if (done()) return true;
      node_.spin_once(0.02);
    }
    return done();
  }

  LcmNode node_;
  std::vector<std::unique_ptr<LoggedService>> services_;
  std::unique_ptr<testing::ChildProcess> planner_;
  int committed_ = 0, committed_long_ = 0, missed_ = 0, touchdowns_ = 0, falls_ = 0;
  int32_t last_touchdown_index_ = -1;
  std::string fall_reason_;
};

TEST_F(WalkingChain, AFrozenPlannerMissesItsDeadlineAndTheQueuedPlanKeepsRunning) {
  // The first LIDAR sweep takes ~6 s, then the robot walks on multi-step plans.
  ASSERT_TRUE(spin_until([&] { return committed_long_ >= 1 && touchdowns_ >= 2; }, 60.0))
      << "the chain never started walking: " << committed_ << " plans committed, " << touchdowns_ << " touchdowns";
  const int touchdowns_before = touchdowns_;
  const int committed_before = committed_;
  planner_->signal(SIGSTOP);
  ASSERT_TRUE(spin_until([&] { return missed_ >= 1; }, 10.0)) << "no re-plan missed its deadline with the planner frozen";
  // Missing the re-plan does not stop the robot: it walks on along the plan it has.
  EXPECT_TRUE(spin_until([&] { return touchdowns_ >= touchdowns_before + 2; }, 8.0))
      << "the queued plan stopped: " << touchdowns_ - touchdowns_before << " touchdowns with the planner frozen";
  EXPECT_EQ(committed_, committed_before) << "a frozen planner cannot have answered";

  planner_->signal(SIGCONT);
  EXPECT_TRUE(spin_until([&] { return committed_ > committed_before; }, 20.0)) << "no plan committed after the planner thawed";
  EXPECT_EQ(falls_, 0) << fall_reason_;
}

}  // namespace
}  // namespace foothold
