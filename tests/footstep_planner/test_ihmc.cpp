// Every IHMC planning set (../shared/data/ihmc) with the Atlas defaults and 40 steps. Long
// plans follow a guide (a best-first search over exact footholds) with mixed-integer
// windows along it. IHMC built the sets for its own robot; with Atlas' limits and whole-foot
// containment not every goal can be reached (services/footstep_planner/README.md has the
// details):
//  - partial_gaps: the slab tops are 0.10 m wide, narrower than the 0.15 m sole, and no
//    two of them are coplanar, so no region holds a foot: provably unreachable.
//  - stepping_stones: the stones (axis-aligned as loaded) hold a foot only at yaw within
//    about ±0.47 rad of ±π/2 (or exactly 0 or π, with no slack), and after the turn every
//    stone lies further along x than the last. Proven unreachable below
//    (SteppingStonesHaveNoWholeFootPlan, a sound over-approximation of all plans).
//  - step_after_pitch_up: the free strip around the goal is 0.24 m wide once the block
//    beside it (3 cm higher) is cut out with the obstacle margin, less than the sole is
//    long; the nearest stance is 0.125 m from the goal, outside the 0.1 m tolerance.
// The others must reach the goal within the planner's tolerance (the 2 s goal for these is the bench's).
#include "foothold/footstep_planner/io.hpp"
#include "foothold/footstep_planner/planner.hpp"
#include "independent_check.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <deque>

using namespace foothold::footstep_planner;

namespace {

Problem load(const std::string& set, const PlannerParams& params) {
  const RegionsFile f = read_regions(std::string(FOOTHOLD_TEST_DATA_DIR) + "/ihmc/" + set + ".json", params.nominal_width_m);
  Problem p;
  p.regions = f.regions;
  p.start_left = f.start_left.value();
  p.start_right = f.start_right.value();
  p.goal = f.goal.value();
  return p;
}

// The 2 s for these long plans is a speed goal, measured by footstep-planner-bench;
// here the deadline is three times that, so that a loaded machine (a test run beside a
// build) still finds the plans that the goal's machine finds within 2 s.
PlannerParams ihmc_params() {
  PlannerParams p;
  p.max_steps = 40;
  p.timeout_s = 6.0;
  return p;
}

// What each set must give. kReach: a valid plan whose final stance is at the goal.
// kApproach: status timeout, saying the goal is not reached, with a valid plan that ends
// within `approach_m` of it. kInfeasible: proven unreachable at once.
enum class Expect { kReach, kApproach, kInfeasible };
struct SetCase {
  const char* name;
  Expect expect;
  double approach_m;
};

void PrintTo(const SetCase& c, std::ostream* os) { *os << c.name; }

class IhmcSet : public ::testing::TestWithParam<SetCase> {};

}  // namespace

TEST_P(IhmcSet, PlanAsExpected) {
  const SetCase& set = GetParam();
  const PlannerParams params = ihmc_params();
  const Problem p = load(set.name, params);
  const Plan plan = plan_footsteps(p, params);
  const double start_miss = goal_miss_m(p, {});
  const double miss = goal_miss_m(p, plan.steps);
  std::printf("%s: %s, %zu steps, cost %.4g, %.0f ms, %ld nodes, goal %.2f m -> %.3f m; %s\n", set.name,
              status_name(plan.status), plan.steps.size(), plan.cost, plan.solve_ms, plan.nodes, start_miss, miss,
              plan.message.c_str());
  // Whatever the outcome, every step handed out is walkable.
  EXPECT_EQ(independent_check(p, params, plan.steps), "");
  EXPECT_EQ(validate_plan(p, params, plan.steps), "");
  switch (set.expect) {
    case Expect::kReach:
      EXPECT_TRUE(plan.status == PlanStatus::kOptimal || plan.status == PlanStatus::kFeasible)
          << status_name(plan.status) << " " << plan.message;
      EXPECT_LT(miss, params.goal_tolerance_m);
      break;
    case Expect::kApproach:
      EXPECT_EQ(plan.status, PlanStatus::kTimeout);
      EXPECT_NE(plan.message.find("goal not reached"), std::string::npos) << plan.message;
      ASSERT_FALSE(plan.steps.empty());
      EXPECT_LT(miss, set.approach_m);
      break;
    case Expect::kInfeasible:
      EXPECT_EQ(plan.status, PlanStatus::kInfeasible);
      EXPECT_TRUE(plan.steps.empty());
      EXPECT_EQ(plan.nodes, 0) << "proven by the region graph, without a search";
      break;
  }
  // The deadline is checked between nodes and windows; the slack keeps a loaded machine
  // from failing it.
  EXPECT_LE(plan.solve_ms, 1000 * params.timeout_s + 500);
}

INSTANTIATE_TEST_SUITE_P(AllSets, IhmcSet,
                         ::testing::Values(SetCase{"eod_cinders", Expect::kReach, 0},
                                           SetCase{"jersey_barriers_55cm", Expect::kReach, 0},
                                           SetCase{"partial_gaps", Expect::kInfeasible, 0},
                                           SetCase{"simple_gaps", Expect::kReach, 0},
                                           SetCase{"staircase", Expect::kReach, 0},
                                           SetCase{"step_after_pitch_up", Expect::kApproach, 0.3},
                                           SetCase{"step_ups_and_downs", Expect::kReach, 0},
                                           // Stuck at the turn (see above), 3.1-3.5 m short (5.8 m at the start).
                                           SetCase{"stepping_stones", Expect::kApproach, 4.0}),
                         [](const ::testing::TestParamInfo<SetCase>& info) { return std::string(info.param.name); });

TEST(Ihmc, StaircaseAndStepUpsAreOptimalInOneWindow) {
  // Short enough for the direct window: proven optimal, as before the guide existed.
  const PlannerParams params = ihmc_params();
  for (const char* set : {"staircase", "step_ups_and_downs"}) {
    const Problem p = load(set, params);
    const Plan plan = plan_footsteps(p, params);
    EXPECT_EQ(plan.status, PlanStatus::kOptimal) << set << ": " << plan.message;
    EXPECT_LE(plan.steps.size(), 10u) << set;
  }
}

TEST(Ihmc, SteppingStonesHaveNoWholeFootPlan) {
  // Proof, apart from the planner, that stepping_stones (as loaded) has no plan with the
  // whole sole on a stone: a sound over-approximation. Each foot's abstract state is its
  // region and a 0.1 rad yaw bin; a move between abstract states exists when SOME stance
  // pose in the first and SOME pose in the second make a valid step (reach box, yaw
  // limits; heights are all within 2 mm and ignored). Every real plan maps onto a path of
  // abstract states, so if no abstract path leads to a stance on the goal region, no plan
  // exists. Yaws are sampled every 5 mrad, so the limits are loosened (reach by 1 cm, the
  // sole shrunk by 1 cm, yaw by 6 mrad) to cover what lies between samples.
  const PlannerParams params = ihmc_params();
  const Problem p = load("stepping_stones", params);
  struct Box {
    double x0, x1, y0, y1;
  };
  std::vector<Box> box;
  int goal_region = -1;
  for (const RegionInput& r : p.regions) {
    Box b{1e9, -1e9, 1e9, -1e9};
    for (const auto& v : r.polygon_W) {
      b.x0 = std::min(b.x0, v.x());
      b.x1 = std::max(b.x1, v.x());
      b.y0 = std::min(b.y0, v.y());
      b.y1 = std::max(b.y1, v.y());
    }
    // The box argument needs axis-aligned rectangles, as the set's stones are.
    ASSERT_EQ(r.polygon_W.size(), 4u);
    for (const auto& v : r.polygon_W)
      ASSERT_TRUE((std::abs(v.x() - b.x0) < 1e-9 || std::abs(v.x() - b.x1) < 1e-9) &&
                  (std::abs(v.y() - b.y0) < 1e-9 || std::abs(v.y() - b.y1) < 1e-9));
    if (p.goal.p_W.x() > b.x0 && p.goal.p_W.x() < b.x1 && p.goal.p_W.y() > b.y0 && p.goal.p_W.y() < b.y1)
      goal_region = static_cast<int>(box.size());
    box.push_back(b);
  }
  ASSERT_GE(goal_region, 0);
  const int nr = static_cast<int>(box.size());
  const double slack = 0.01, yaw_slack = 0.006;
  const double fwd = params.max_forward_m + slack, back = params.max_backward_m + slack;
  const double wmin = params.min_width_m - slack, wmax = params.max_width_m + slack;
  const double out = params.yaw_outward_rad + yaw_slack, in = params.yaw_inward_rad + yaw_slack;
  const double hl = 0.5 * params.foot_length_m - 0.5 * slack, hw = 0.5 * params.foot_width_m - 0.5 * slack;
  constexpr int kYaws = 1256, kBins = 63;
  auto wrap = [](double a) { return std::remainder(a, 2 * M_PI); };
  auto bin_of = [&](double th) { return static_cast<int>((wrap(th) + M_PI) / (2 * M_PI) * kBins) % kBins; };
  // Sole centres that keep the (shrunk) sole on region r at yaw th: a box, or none.
  struct Fit {
    double th;
    Box c;
  };
  std::vector<std::vector<Fit>> fits(nr);
  for (int r = 0; r < nr; ++r)
    for (int k = 0; k < kYaws; ++k) {
      const double th = 2 * M_PI * k / kYaws - M_PI;
      const double ex = hl * std::abs(std::cos(th)) + hw * std::abs(std::sin(th));
      const double ey = hl * std::abs(std::sin(th)) + hw * std::abs(std::cos(th));
      if (box[r].x1 - box[r].x0 >= 2 * ex && box[r].y1 - box[r].y0 >= 2 * ey)
        fits[r].push_back({th, {box[r].x0 + ex, box[r].x1 - ex, box[r].y0 + ey, box[r].y1 - ey}});
    }
  // Does the axis-aligned box D of displacements meet the reach box (rotated by th)?
  auto meets = [&](const Box& d, double th, double sigma) {
    const Eigen::Vector2d u(std::cos(th), std::sin(th)), v(-sigma * std::sin(th), sigma * std::cos(th));
    const std::array<Eigen::Vector2d, 4> a = {Eigen::Vector2d(d.x0, d.y0), Eigen::Vector2d(d.x1, d.y0),
                                              Eigen::Vector2d(d.x1, d.y1), Eigen::Vector2d(d.x0, d.y1)};
    const std::array<Eigen::Vector2d, 4> b = {-back * u + wmin * v, fwd * u + wmin * v, fwd * u + wmax * v,
                                              -back * u + wmax * v};
    for (const auto* poly : {&a, &b})
      for (int i = 0; i < 4; ++i) {
        const Eigen::Vector2d e = (*poly)[(i + 1) % 4] - (*poly)[i];
        const Eigen::Vector2d n(e.y(), -e.x());
        double alo = 1e300, ahi = -1e300, blo = 1e300, bhi = -1e300;
        for (const auto& q : a) alo = std::min(alo, n.dot(q)), ahi = std::max(ahi, n.dot(q));
        for (const auto& q : b) blo = std::min(blo, n.dot(q)), bhi = std::max(bhi, n.dot(q));
        if (ahi < blo || bhi < alo) return false;
      }
    return true;
  };
  // moves[side][stance state] = states the moving foot of that side can reach.
  const int ns = nr * kBins;
  std::vector<std::vector<int>> moves[2] = {std::vector<std::vector<int>>(ns), std::vector<std::vector<int>>(ns)};
  for (int side = 0; side < 2; ++side) {
    const double sigma = side == 0 ? 1.0 : -1.0;  // 0: the left foot moves
    std::vector<char> seen(static_cast<size_t>(ns) * ns, 0);
    for (int b = 0; b < nr; ++b)
      for (int c = 0; c < nr; ++c) {
        const double gx = std::max({0.0, box[c].x0 - box[b].x1, box[b].x0 - box[c].x1});
        const double gy = std::max({0.0, box[c].y0 - box[b].y1, box[b].y0 - box[c].y1});
        if (std::hypot(gx, gy) > 0.6) continue;
        for (const Fit& fb : fits[b])
          for (const Fit& fc : fits[c]) {
            const double dyaw = sigma * wrap(fc.th - fb.th);
            if (dyaw > out || dyaw < -in) continue;
            const int from = b * kBins + bin_of(fb.th), to = c * kBins + bin_of(fc.th);
            char& done = seen[static_cast<size_t>(from) * ns + to];
            if (done) continue;
            const Box d{fc.c.x0 - fb.c.x1, fc.c.x1 - fb.c.x0, fc.c.y0 - fb.c.y1, fc.c.y1 - fb.c.y0};
            if (meets(d, fb.th, sigma)) {
              done = 1;
              moves[side][from].push_back(to);
            }
          }
      }
  }
  // Breadth-first over (left state, right state, foot to move) from the start stance.
  std::vector<char> visited(static_cast<size_t>(ns) * ns * 2, 0);
  std::deque<std::array<int, 3>> queue;
  const int start_region = 0;
  for (const FootPose* f : {&p.start_left, &p.start_right})
    ASSERT_TRUE(f->p_W.x() > box[start_region].x0 && f->p_W.x() < box[start_region].x1 &&
                f->p_W.y() > box[start_region].y0 && f->p_W.y() < box[start_region].y1);
  for (int m = 0; m < 2; ++m) {
    const std::array<int, 3> s0 = {start_region * kBins + bin_of(p.start_left.yaw_rad),
                                   start_region * kBins + bin_of(p.start_right.yaw_rad), m};
    visited[(static_cast<size_t>(s0[0]) * ns + s0[1]) * 2 + m] = 1;
    queue.push_back(s0);
  }
  std::vector<char> stood(nr, 0);
  bool goal_stance = false;
  while (!queue.empty()) {
    const auto [l, r, m] = queue.front();
    queue.pop_front();
    stood[l / kBins] = stood[r / kBins] = 1;
    goal_stance = goal_stance || (l / kBins == goal_region && r / kBins == goal_region);
    for (int to : moves[m][m == 0 ? r : l]) {
      const int nl = m == 0 ? to : l, nrr = m == 0 ? r : to;
      char& v = visited[(static_cast<size_t>(nl) * ns + nrr) * 2 + (1 - m)];
      if (v) continue;
      v = 1;
      queue.push_back({nl, nrr, 1 - m});
    }
  }
  EXPECT_FALSE(goal_stance);
  // Not vacuous: the abstraction walks onto the first stones, only the turn stops it.
  const int stones_stood = static_cast<int>(std::count(stood.begin(), stood.end(), 1));
  EXPECT_GE(stones_stood, 8);
  EXPECT_FALSE(stood[goal_region]);
}
