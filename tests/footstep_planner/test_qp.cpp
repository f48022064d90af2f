// The banded interior-point QP against problems with known answers.
#include "foothold/footstep_planner/banded_qp.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

using namespace foothold::footstep_planner;

namespace {

LinearForm form(std::initializer_list<std::pair<int, double>> terms, double constant) {
  LinearForm f;
  for (const auto& [i, c] : terms) f.add(i, c);
  f.constant = constant;
  return f;
}

}  // namespace

TEST(BandedQp, ProjectsOntoABoxCorner) {
  // min (x-3)² + (y+2)² s.t. x <= 1, y >= -1  ->  (1, -1), value 4 + 1.
  BandedQp qp;
  qp.reset(2, 1);
  qp.add_square(form({{0, 1.0}}, -3.0), 1.0);
  qp.add_square(form({{1, 1.0}}, 2.0), 1.0);
  qp.add_constraint(form({{0, 1.0}}, -1.0));
  qp.add_constraint(form({{1, -1.0}}, -1.0));
  ASSERT_EQ(qp.solve(std::numeric_limits<double>::infinity()), QpResult::kOptimal);
  EXPECT_NEAR(qp.solution()[0], 1.0, 1e-6);
  EXPECT_NEAR(qp.solution()[1], -1.0, 1e-6);
  EXPECT_NEAR(qp.objective(), 5.0, 1e-6);
  EXPECT_LE(qp.lower_bound(), qp.objective() + 1e-6);
  EXPECT_GE(qp.lower_bound(), qp.objective() - 1e-4);
}

TEST(BandedQp, ChainMatchesTheClosedForm) {
  // A chain x0..x9 pulled towards 0 at one end and 10 at the other, with differences
  // penalised and every x_i <= 4: the unconstrained chain is linear 0.9..9.1-ish; the bound
  // clips it. Check KKT: the solution is feasible and no cheaper feasible point nearby.
  const int n = 10;
  BandedQp qp;
  qp.reset(n, 1);
  qp.add_square(form({{0, 1.0}}, 0.0), 1.0);
  qp.add_square(form({{n - 1, 1.0}}, -10.0), 1.0);
  for (int i = 1; i < n; ++i) qp.add_square(form({{i, 1.0}, {i - 1, -1.0}}, 0.0), 1.0);
  for (int i = 0; i < n; ++i) qp.add_constraint(form({{i, 1.0}}, -4.0));
  ASSERT_EQ(qp.solve(std::numeric_limits<double>::infinity()), QpResult::kOptimal);
  const auto v = qp.solution();
  for (int i = 0; i < n; ++i) EXPECT_LE(v[i], 4.0 + 1e-7);
  // With the end at 4 the optimum puts the rest on the line from 0-ish: all differences equal.
  EXPECT_NEAR(v[n - 1], 4.0, 1e-6);
  for (int i = 1; i < n - 1; ++i) EXPECT_NEAR(v[i + 1] - v[i], v[1] - v[0], 1e-5);
}

TEST(BandedQp, DetectsInfeasibility) {
  // x <= 1 and x >= 2.
  BandedQp qp;
  qp.reset(1, 0);
  qp.add_square(form({{0, 1.0}}, 0.0), 1.0);
  qp.add_constraint(form({{0, 1.0}}, -1.0));
  qp.add_constraint(form({{0, -1.0}}, 2.0));
  EXPECT_EQ(qp.solve(std::numeric_limits<double>::infinity()), QpResult::kInfeasible);
}

TEST(BandedQp, StopsAtTheCutoffWithAValidBound) {
  // Optimum 5 (first test); a cutoff of 3 must be proven exceeded.
  BandedQp qp;
  qp.reset(2, 1);
  qp.add_square(form({{0, 1.0}}, -3.0), 1.0);
  qp.add_square(form({{1, 1.0}}, 2.0), 1.0);
  qp.add_constraint(form({{0, 1.0}}, -1.0));
  qp.add_constraint(form({{1, -1.0}}, -1.0));
  EXPECT_EQ(qp.solve(3.0), QpResult::kCutoff);
  EXPECT_GE(qp.lower_bound(), 3.0);
  EXPECT_LE(qp.lower_bound(), 5.0 + 1e-9);
}

namespace {

// The chain of ChainMatchesTheClosedForm with every x_i <= 4 (tags 0..9) and, for the
// child, one more row x_k <= limit (tag 100), as a branch-and-bound child adds its step's rows.
void chain(BandedQp& qp, int k, double limit) {
  const int n = 10;
  qp.reset(n, 1);
  qp.add_square(form({{0, 1.0}}, 0.0), 1.0);
  qp.add_square(form({{n - 1, 1.0}}, -10.0), 1.0);
  for (int i = 1; i < n; ++i) qp.add_square(form({{i, 1.0}, {i - 1, -1.0}}, 0.0), 1.0);
  for (int i = 0; i < n; ++i) qp.add_constraint(form({{i, 1.0}}, -4.0), i);
  if (k >= 0) qp.add_constraint(form({{k, 1.0}}, -limit), 100);
}

// The unconstrained chain solved, its final iterate saved for a child to start from.
void solve_parent(BandedQp* parent, QpIterate* iterate) {
  chain(*parent, -1, 0.0);
  ASSERT_EQ(parent->solve(std::numeric_limits<double>::infinity()), QpResult::kOptimal);
  parent->save_iterate(iterate);
}

}  // namespace

TEST(BandedQp, WarmStartFromTheParentReachesTheChildsOptimumSooner) {
  const double inf = std::numeric_limits<double>::infinity();
  BandedQp parent;
  QpIterate iterate;
  solve_parent(&parent, &iterate);
  ASSERT_FALSE(::testing::Test::HasFatalFailure());
  ASSERT_EQ(iterate.tags.size(), 10u);
  const std::vector<double> start = parent.solution();

  BandedQp cold, warm;
  chain(cold, 6, 2.0);
  ASSERT_EQ(cold.solve(inf), QpResult::kOptimal);
  chain(warm, 6, 2.0);
  warm.warm_start(start, &iterate);
  ASSERT_EQ(warm.solve(inf), QpResult::kOptimal);
  EXPECT_NEAR(warm.objective(), cold.objective(), 1e-7);
  for (int i = 0; i < 10; ++i) EXPECT_NEAR(warm.solution()[i], cold.solution()[i], 1e-5) << i;
  EXPECT_NEAR(warm.solution()[6], 2.0, 1e-6);
  EXPECT_LT(warm.iterations(), cold.iterations());
  // The parent's point violates the child's new row; the start need not be feasible.
  EXPECT_GT(start[6], 2.0);
}

TEST(BandedQp, WarmStartKeepsInfeasibilityAndCutoffSound) {
  const double inf = std::numeric_limits<double>::infinity();
  BandedQp parent;
  QpIterate iterate;
  solve_parent(&parent, &iterate);
  ASSERT_FALSE(::testing::Test::HasFatalFailure());
  // x_3 <= -1 with x_3 >= 0 added: infeasible whatever the start.
  BandedQp child;
  chain(child, 3, -1.0);
  child.add_constraint(form({{3, -1.0}}, 0.0), 101);
  child.warm_start(parent.solution(), &iterate);
  EXPECT_EQ(child.solve(inf), QpResult::kInfeasible);
  // A cutoff below the child's optimum is proven, and the bound never exceeds the optimum.
  BandedQp exact;
  chain(exact, 6, 2.0);
  ASSERT_EQ(exact.solve(inf), QpResult::kOptimal);
  BandedQp cut;
  chain(cut, 6, 2.0);
  cut.warm_start(parent.solution(), &iterate);
  EXPECT_EQ(cut.solve(exact.objective() - 0.5), QpResult::kCutoff);
  EXPECT_GE(cut.lower_bound(), exact.objective() - 0.5);
  EXPECT_LE(cut.lower_bound(), exact.objective() + 1e-9);
}

TEST(BandedQp, StopGapGivesAProvenBoundWithinTheGapInFewerIterations) {
  const double inf = std::numeric_limits<double>::infinity();
  BandedQp full, early;
  chain(full, 6, 2.0);
  ASSERT_EQ(full.solve(inf), QpResult::kOptimal);
  chain(early, 6, 2.0);
  ASSERT_EQ(early.solve(inf, 1e-3), QpResult::kOptimal);
  EXPECT_LE(early.lower_bound(), full.objective() + 1e-9);
  EXPECT_GE(early.lower_bound(), full.objective() - 1e-3 * std::abs(full.objective()));
  EXPECT_LT(early.iterations(), full.iterations());
}

TEST(BandedQp, VariablesNothingCouplesAreSolvedApart) {
  // x1 and x3 appear in no row and no cross term (a node's z on a chosen plane, its (c, s)
  // on a chosen chord): x1 = 2 from its own square, x3 = 0. x0 and x2 are coupled:
  // min (x0-3)² + (x2+1)² + (x0-x2)² s.t. x0 <= 1 -> x0 = 1, x2 = 0, value 6.
  BandedQp qp;
  qp.reset(4, 3);
  qp.add_square(form({{1, 1.0}}, -2.0), 1.0);
  qp.add_diagonal(3, 1.0);
  qp.add_square(form({{0, 1.0}}, -3.0), 1.0);
  qp.add_square(form({{2, 1.0}}, 1.0), 1.0);
  qp.add_square(form({{0, 1.0}, {2, -1.0}}, 0.0), 1.0);
  qp.add_constraint(form({{0, 1.0}}, -1.0));
  ASSERT_EQ(qp.solve(std::numeric_limits<double>::infinity()), QpResult::kOptimal);
  const auto v = qp.solution();
  ASSERT_EQ(v.size(), 4u);
  EXPECT_NEAR(v[0], 1.0, 1e-6);
  EXPECT_NEAR(v[1], 2.0, 1e-12);
  EXPECT_NEAR(v[2], 0.0, 1e-6);
  EXPECT_EQ(v[3], 0.0);
  EXPECT_NEAR(qp.objective(), 6.0, 1e-6);
  EXPECT_LE(qp.lower_bound(), qp.objective() + 1e-6);
  EXPECT_GE(qp.lower_bound(), 6.0 - 1e-4);
  // The same with x1's square shifted: the bound must move with the isolated part too.
  BandedQp shifted;
  shifted.reset(4, 3);
  shifted.add_square(form({{1, 1.0}}, -2.0), 1.0);
  shifted.add_linear(1, 2.0);  // (x1-2)² + 2 x1: minimiser 1, value 1 + 2 = 3
  shifted.add_diagonal(3, 1.0);
  shifted.add_square(form({{0, 1.0}}, -3.0), 1.0);
  shifted.add_square(form({{2, 1.0}}, 1.0), 1.0);
  shifted.add_square(form({{0, 1.0}, {2, -1.0}}, 0.0), 1.0);
  shifted.add_constraint(form({{0, 1.0}}, -1.0));
  ASSERT_EQ(shifted.solve(std::numeric_limits<double>::infinity()), QpResult::kOptimal);
  EXPECT_NEAR(shifted.solution()[1], 1.0, 1e-12);
  EXPECT_NEAR(shifted.objective(), 9.0, 1e-6);
  EXPECT_NEAR(shifted.lower_bound(), 9.0, 1e-4);
}

TEST(BandedQp, RowsWithoutTermsHoldOrMakeTheProblemInfeasible) {
  // A height limit between two flat regions has no variable left: 0.1 - 0.25 <= 0 holds and
  // changes nothing, 0.3 - 0.25 <= 0 does not, whatever v is.
  BandedQp qp;
  qp.reset(2, 1);
  qp.add_square(form({{0, 1.0}}, -3.0), 1.0);
  qp.add_square(form({{1, 1.0}}, 2.0), 1.0);
  qp.add_constraint(form({{0, 1.0}}, -1.0));
  qp.add_constraint(form({}, 0.1 - 0.25));
  ASSERT_EQ(qp.solve(std::numeric_limits<double>::infinity()), QpResult::kOptimal);
  EXPECT_NEAR(qp.solution()[0], 1.0, 1e-6);
  EXPECT_NEAR(qp.objective(), 4.0, 1e-6);
  qp.reset(2, 1);
  qp.add_square(form({{0, 1.0}}, -3.0), 1.0);
  qp.add_square(form({{1, 1.0}}, 2.0), 1.0);
  qp.add_constraint(form({}, 0.3 - 0.25));
  EXPECT_EQ(qp.solve(std::numeric_limits<double>::infinity()), QpResult::kInfeasible);
  EXPECT_EQ(qp.lower_bound(), std::numeric_limits<double>::infinity());
  qp.reset(2, 1);
  qp.add_square(form({{0, 1.0}}, -3.0), 1.0);
  qp.add_square(form({{1, 1.0}}, 2.0), 1.0);
  qp.add_constraint(form({}, 0.3 - 0.25));
  EXPECT_EQ(qp.solve(10.0), QpResult::kCutoff);
}
