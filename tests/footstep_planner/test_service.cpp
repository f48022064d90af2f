// The LCM service end to end (inside its own network namespace): a request on
// FOOTSTEP_PLAN_REQUEST is answered on FOOTSTEP_PLAN_RESPONSE with a walkable plan.
#include "foothold/common/geometry.hpp"
#include "foothold/footstep_planner/lcm_convert.hpp"

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

using namespace foothold;
using namespace foothold::footstep_planner;

namespace {

drc::iris_region_t floor_region() {
  drc::iris_region_t r{};
  const double rows[4][3] = {{1, 0, 3}, {-1, 0, 1}, {0, 1, 1}, {0, -1, 1}};
  r.lin_con.m = 4;
  r.lin_con.n = 3;
  r.lin_con.m_times_n = 12;
  r.lin_con.A.assign(12, 0.0);
  for (int k = 0; k < 4; ++k) {
    r.lin_con.A[k] = rows[k][0];
    r.lin_con.A[4 + k] = rows[k][1];
    r.lin_con.b.push_back(rows[k][2]);
  }
  r.seed_pose = to_position_3d(make_isometry(0, 0, 0, 0, 0, 0));
  return r;
}

struct Listener {
  bool got = false;
  drc::footstep_plan_t plan;
  void on(const lcm::ReceiveBuffer*, const std::string&, const drc::footstep_plan_t* msg) {
    plan = *msg;
    got = true;
  }
};

}  // namespace

TEST(Service, AnswersARequest) {
  const char* bin = std::getenv("FOOTHOLD_BIN");
  const std::string exe = std::string(bin ? bin : FOOTHOLD_BINARY_DIR "/bin") + "/footstep-planner";
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    execl(exe.c_str(), exe.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  lcm::LCM lcm;
  ASSERT_TRUE(lcm.good());
  Listener listener;
  lcm.subscribe("FOOTSTEP_PLAN_RESPONSE", &Listener::on, &listener);

  drc::footstep_plan_request_t req{};
  req.utime = 42;
  req.iris_regions = {floor_region()};
  req.num_iris_regions = 1;
  drc::footstep_t left{}, right{};
  left.pos = to_position_3d(make_isometry(0, 0.13, 0, 0, 0, 0));
  right.pos = to_position_3d(make_isometry(0, -0.13, 0, 0, 0, 0));
  right.is_right_foot = true;
  req.existing_steps = {left, right};
  req.num_existing_steps = 2;
  req.goal_pos = to_position_3d(make_isometry(1.0, 0, 0, 0, 0, 0));

  const auto t0 = std::chrono::steady_clock::now();
  while (!listener.got && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(10)) {
    lcm.publish("FOOTSTEP_PLAN_REQUEST", &req);  // repeated until the service has subscribed
    lcm.handleTimeout(500);
  }
  kill(pid, SIGTERM);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(listener.got) << "no FOOTSTEP_PLAN_RESPONSE";
  EXPECT_EQ(listener.plan.utime, 42);
  ASSERT_GE(listener.plan.num_steps, 3);
  EXPECT_EQ(listener.plan.iris_region_assignments.size(), static_cast<size_t>(listener.plan.num_steps));
  const auto& last = listener.plan.footsteps.back().pos.translation;
  EXPECT_NEAR(last.x, 1.0, 0.1);
  EXPECT_EQ(listener.plan.footsteps.back().infeasibility, 0.0);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
}
