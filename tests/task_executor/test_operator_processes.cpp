// The real task-executor and task-panel processes over LCM (own network namespace): a
// scripted operator rejects a prompt, the queue pauses with the reason, the operator sends
// continue, accepts the repeated prompt, and the sequence finishes.
#include <gtest/gtest.h>

#include <foothold/task_command_t.hpp>
#include <foothold/task_status_t.hpp>

#include <fstream>

#include "foothold/common/lcm_node.hpp"
#include "foothold/common/time.hpp"
#include "process.hpp"

namespace foothold {
namespace {

using testing::ChildProcess;
using testing::foothold_bin;

class ExecutorTest : public ::testing::Test {
 protected:
  void SetUp() override {
    sequence_ = ::testing::TempDir() + "/foothold_operator_sequence.yaml";
    std::ofstream(sequence_) << "name: operator test\n"
                                "tasks:\n"
                                "  - {type: prompt, name: approve, message: \"approve the footstep plan\"}\n"
                                "  - {type: print, name: done, message: \"approved\"}\n";
    node_.subscribe<foothold::task_status_t>("TASK_STATUS", [this](const foothold::task_status_t& msg, const Received&) {
      status_ = msg;
      ++statuses_;
    });
    executor_ = ChildProcess({foothold_bin("task-executor"), "--sequence", sequence_, "--goal", "0,0"});
    ASSERT_TRUE(executor_.started());
  }

  template <class Done>
  bool wait_for(Done done, double timeout_s = 10.0) {
    Stopwatch watch;
    while (watch.elapsed_s() < timeout_s) {
      if (status_ && done(*status_)) return true;
      node_.spin_once(0.02);
    }
    return false;
  }

  int panel(std::vector<std::string> args) {
    args.insert(args.begin(), foothold_bin("task-panel"));
    ChildProcess p(args);
    return p.wait(20.0);
  }

  std::string sequence_;
  LcmNode node_;
  ChildProcess executor_;
  std::optional<foothold::task_status_t> status_;
  int statuses_ = 0;
};

TEST_F(ExecutorTest, RejectPausesTheQueueAndContinueResumesIt) {
  ASSERT_TRUE(wait_for([](const auto& s) { return s.has_current && s.current.name == "approve"; }));
  EXPECT_EQ(panel({"--answer", "reject", "--timeout", "10"}), 0);
  ASSERT_TRUE(wait_for([](const auto& s) { return s.state == foothold::task_status_t::STATE_PAUSED; }));
  EXPECT_NE(status_->pause_reason.find("rejected"), std::string::npos) << status_->pause_reason;
  EXPECT_NE(status_->pause_reason.find("approve the footstep plan"), std::string::npos);
  ASSERT_FALSE(status_->history.empty());
  EXPECT_EQ(status_->history.back().result, foothold::task_record_t::RESULT_REJECTED);

  // Garbage on the command channel is dropped; the executor keeps running.
  foothold::task_command_t bogus{};
  bogus.utime = now_utime();
  bogus.command = 99;
  node_.publish("TASK_COMMAND", bogus);

  EXPECT_EQ(panel({"--command", "continue"}), 0);
  ASSERT_TRUE(wait_for([](const auto& s) { return s.state == foothold::task_status_t::STATE_RUNNING; }));
  EXPECT_EQ(panel({"--answer", "accept", "--timeout", "10"}), 0);
  ASSERT_TRUE(wait_for([](const auto& s) { return s.state == foothold::task_status_t::STATE_FINISHED; }));
  ASSERT_EQ(status_->history.size(), 3u);
  EXPECT_EQ(status_->history[1].result, foothold::task_record_t::RESULT_SUCCEEDED);
  EXPECT_EQ(status_->history[2].message, "approved");
  EXPECT_TRUE(executor_.running());

  executor_.signal(SIGTERM);
  EXPECT_EQ(executor_.wait(5.0), 0);
}

TEST_F(ExecutorTest, StatusIsPublishedAtTwoHertzWhileWaiting) {
  ASSERT_TRUE(wait_for([](const auto& s) { return s.has_current; }));
  const int before = statuses_;
  Stopwatch watch;
  while (watch.elapsed_s() < 2.1) node_.spin_once(0.02);
  EXPECT_GE(statuses_ - before, 3);  // 2 Hz: about 4 in 2 s
  EXPECT_LE(statuses_ - before, 8);
}

}  // namespace
}  // namespace foothold
