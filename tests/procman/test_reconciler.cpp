// The deputy's decisions on a fake clock: the protocol rules of INTERFACES.md, one by one.
#include <gtest/gtest.h>
#include <signal.h>

#include "foothold/procman/reconciler.hpp"

using namespace foothold::procman;

namespace {

Order order(int32_t id, int32_t runid, bool force_quit = false, bool respawn = false) {
  Order o;
  o.sheriff_id = id;
  o.spec.name = "cmd" + std::to_string(id);
  o.spec.exec_str = "sleep 100";
  o.spec.auto_respawn = respawn;
  o.spec.stop_signal = SIGINT;
  o.spec.stop_time_allowed_s = 2.0;
  o.desired_runid = runid;
  o.force_quit = force_quit;
  return o;
}

bool is(const Action& a, Action::Kind kind, int32_t id, int signal = 0) {
  return a.kind == kind && a.sheriff_id == id && a.signal == signal;
}

}  // namespace

TEST(ProcmanReconciler, StartsWhenRunIdsDifferAndOnlyOnce) {
  Reconciler r;
  r.set_orders({order(1, 0), order(2, 1)});
  auto a = r.plan(0);
  ASSERT_EQ(a.size(), 1u);  // runid 0 == actual 0: command 1 stays stopped
  EXPECT_TRUE(is(a[0], Action::Kind::kStart, 2));
  EXPECT_FALSE(a[0].respawn);
  r.on_started(2, 100, 0);
  EXPECT_TRUE(r.plan(0.1).empty());
  r.set_orders({order(1, 0), order(2, 1)});  // the same orders again (1 Hz): nothing to do
  EXPECT_TRUE(r.plan(1.0).empty());
  EXPECT_EQ(r.find(2)->actual_runid, 1);
  EXPECT_EQ(r.find(2)->state, RunState::kRunning);
}

TEST(ProcmanReconciler, ForceQuitStopsThenKillsAfterStopTimeAllowed) {
  Reconciler r;
  r.set_orders({order(1, 1)});
  r.plan(0);
  r.on_started(1, 100, 0);
  r.set_orders({order(1, 1, true)});
  auto a = r.plan(10.0);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_TRUE(is(a[0], Action::Kind::kSignal, 1, SIGINT));
  EXPECT_EQ(r.find(1)->state, RunState::kStopping);
  EXPECT_DOUBLE_EQ(r.next_deadline_s(), 12.0);
  EXPECT_TRUE(r.plan(11.9).empty());
  a = r.plan(12.0);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_TRUE(is(a[0], Action::Kind::kSignal, 1, SIGKILL));
  EXPECT_TRUE(r.plan(13.0).empty());  // SIGKILL once
  r.on_leader_exited(1, SIGKILL, false, 12.01);
  EXPECT_EQ(r.find(1)->state, RunState::kStopped);
  EXPECT_EQ(r.find(1)->exit_status, SIGKILL);
  EXPECT_TRUE(r.plan(20.0).empty());  // force_quit: stays stopped
}

TEST(ProcmanReconciler, RestartStopsThenStartsTheNewRun) {
  Reconciler r;
  r.set_orders({order(1, 1)});
  r.plan(0);
  r.on_started(1, 100, 0);
  r.set_orders({order(1, 2)});
  auto a = r.plan(5);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_TRUE(is(a[0], Action::Kind::kSignal, 1, SIGINT));
  r.on_leader_exited(1, 2 /* killed by SIGINT */, false, 5.1);
  a = r.plan(5.1);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_TRUE(is(a[0], Action::Kind::kStart, 1));
  EXPECT_EQ(r.find(1)->actual_runid, 2);
}

TEST(ProcmanReconciler, CommandsMissingFromOrdersAreStoppedAndForgotten) {
  Reconciler r;
  r.set_orders({order(1, 1), order(2, 0)});
  r.plan(0);
  r.on_started(1, 100, 0);
  r.set_orders({});
  auto a = r.plan(1);
  ASSERT_EQ(a.size(), 2u);  // 1 is signalled; 2 never ran and is forgotten at once
  EXPECT_TRUE(is(a[0], Action::Kind::kSignal, 1, SIGINT));
  EXPECT_TRUE(is(a[1], Action::Kind::kForget, 2));
  r.on_leader_exited(1, 0, false, 1.1);
  a = r.plan(1.1);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_TRUE(is(a[0], Action::Kind::kForget, 1));
  EXPECT_TRUE(r.commands().empty());
}

TEST(ProcmanReconciler, RespawnBacksOffFrom10msDoublingTo1s) {
  Reconciler r;
  r.set_orders({order(1, 1, false, true)});
  double t = 0;
  ASSERT_EQ(r.plan(t).size(), 1u);
  r.on_started(1, 100, t);
  const double expected[] = {0.01, 0.02, 0.04, 0.08, 0.16, 0.32, 0.64, 1.0, 1.0};
  for (double delay : expected) {
    t += 0.005;  // dies within a second
    r.on_leader_exited(1, 1 << 8, false, t);
    EXPECT_NEAR(r.next_deadline_s() - t, delay, 1e-9);
    EXPECT_TRUE(r.plan(t + delay - 1e-6).empty());
    auto a = r.plan(t + delay);
    ASSERT_EQ(a.size(), 1u);
    EXPECT_TRUE(is(a[0], Action::Kind::kStart, 1));
    EXPECT_TRUE(a[0].respawn);
    t += delay;
    r.on_started(1, 100, t);
  }
  // A run that lasted more than a second resets the back-off.
  t += 5.0;
  r.on_leader_exited(1, 0, false, t);
  EXPECT_NEAR(r.next_deadline_s() - t, 0.01, 1e-9);
  EXPECT_EQ(r.find(1)->respawns, 9);
  EXPECT_EQ(r.find(1)->actual_runid, 1);  // respawns keep the run id
}

TEST(ProcmanReconciler, NoRespawnAfterAStopOrWithoutAutoRespawn) {
  Reconciler r;
  r.set_orders({order(1, 1, false, true), order(2, 1)});
  r.plan(0);
  r.on_started(1, 100, 0);
  r.on_started(2, 200, 0);
  r.on_leader_exited(2, 3 << 8, false, 0.5);
  EXPECT_TRUE(r.plan(10).empty());
  EXPECT_EQ(r.find(2)->exit_status, 3 << 8);
  r.set_orders({order(1, 1, true, true), order(2, 1)});
  r.plan(11);
  r.on_leader_exited(1, SIGINT, false, 11.1);
  EXPECT_TRUE(r.plan(20).empty());
  // A respawn that was due is cancelled by force_quit too.
  r.set_orders({order(1, 2, false, true), order(2, 1)});
  r.plan(21);
  r.on_started(1, 101, 21);
  r.on_leader_exited(1, 1 << 8, false, 21.1);
  r.set_orders({order(1, 2, true, true), order(2, 1)});
  EXPECT_TRUE(r.plan(30).empty());
}

TEST(ProcmanReconciler, LeftoversOfAnExitedLeaderAreStoppedBeforeTheCommandCountsAsStopped) {
  Reconciler r;
  r.set_orders({order(1, 1, false, true)});
  r.plan(0);
  r.on_started(1, 100, 0);
  r.on_leader_exited(1, 0, /*others_alive=*/true, 3.0);
  EXPECT_EQ(r.find(1)->state, RunState::kRunning);
  auto a = r.plan(3.0);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_TRUE(is(a[0], Action::Kind::kSignal, 1, SIGINT));
  EXPECT_EQ(r.find(1)->state, RunState::kStopping);
  a = r.plan(5.0);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_TRUE(is(a[0], Action::Kind::kSignal, 1, SIGKILL));
  r.on_all_exited(1, 5.01);
  EXPECT_EQ(r.find(1)->state, RunState::kStopped);
  // The command ended by itself, so auto_respawn applies (the run lasted > 1 s).
  EXPECT_NEAR(r.next_deadline_s(), 5.02, 1e-9);
}

TEST(ProcmanReconciler, AFailedStartIsARunThatExited127) {
  Reconciler r;
  r.set_orders({order(1, 1, false, true)});
  ASSERT_EQ(r.plan(0).size(), 1u);
  r.on_start_failed(1, 0);
  EXPECT_EQ(r.find(1)->exit_status, 127 << 8);
  EXPECT_EQ(r.find(1)->state, RunState::kStopped);
  EXPECT_NEAR(r.next_deadline_s(), 0.01, 1e-9);
}
