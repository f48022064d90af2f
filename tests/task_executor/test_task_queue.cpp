#include <gtest/gtest.h>

#include "fake_stack.hpp"
#include "foothold/task_executor/task_queue.hpp"
#include "foothold/task_executor/tasks.hpp"

namespace foothold::task_executor {
namespace {

using testing::FakeStack;

Sequence load(const std::string& yaml) {
  return load_sequence(Config::parse(yaml, "sequence.yaml"), SequenceDefaults{});
}

const char* kApproval = R"(
name: approval demo
tasks:
  - {type: print, name: hello, message: "hello operator"}
  - {type: prompt, name: approve, message: "approve the footstep plan"}
  - {type: delay, name: wait, seconds: 1.0}
)";

void run_ticks(TaskQueue& queue, FakeStack& stack, int n, int64_t dt_us = 20'000) {
  for (int i = 0; i < n; ++i) {
    queue.tick(stack);
    stack.now += dt_us;
  }
}

TEST(TaskQueue, RunsTasksInOrderAndWaitsForThePrompt) {
  FakeStack stack;
  TaskQueue queue;
  std::vector<std::string> events;
  queue.set_listener([&](const std::string& e) { events.push_back(e); });
  queue.load("approval demo", load(kApproval).tasks, stack);
  run_ticks(queue, stack, 10);
  EXPECT_EQ(stack.said, std::vector<std::string>{"hello operator"});
  ASSERT_EQ(stack.prompts.size(), 1u);
  auto snap = queue.snapshot();
  EXPECT_EQ(snap.state, QueueState::kRunning);
  EXPECT_EQ(snap.current_name, "approve");
  ASSERT_EQ(snap.pending.size(), 1u);
  EXPECT_EQ(snap.pending[0].name, "wait");

  stack.answers[1] = true;
  run_ticks(queue, stack, 5);
  EXPECT_EQ(queue.snapshot().current_name, "wait");
  run_ticks(queue, stack, 60);  // 1.2 s of ticks
  EXPECT_EQ(queue.state(), QueueState::kFinished);
  snap = queue.snapshot();
  ASSERT_EQ(snap.history.size(), 3u);
  EXPECT_EQ(snap.history[1].message, "accepted");
  EXPECT_FALSE(events.empty());
}

TEST(TaskQueue, RejectedPromptPausesWithTheReasonAndContinueRetries) {
  FakeStack stack;
  TaskQueue queue;
  queue.load("approval demo", load(kApproval).tasks, stack);
  run_ticks(queue, stack, 3);
  stack.answers[1] = false;  // the operator rejects
  run_ticks(queue, stack, 3);
  EXPECT_EQ(queue.state(), QueueState::kPaused);
  EXPECT_NE(queue.snapshot().pause_reason.find("rejected"), std::string::npos);
  EXPECT_NE(queue.snapshot().pause_reason.find("approve the footstep plan"), std::string::npos);
  EXPECT_EQ(queue.snapshot().current_name, "approve");
  EXPECT_EQ(queue.snapshot().history.back().result, TaskResult::Kind::kRejected);

  run_ticks(queue, stack, 5);  // paused: nothing happens
  EXPECT_EQ(stack.prompts.size(), 1u);
  queue.resume();  // the prompt is asked again
  run_ticks(queue, stack, 2);
  ASSERT_EQ(stack.prompts.size(), 2u);
  stack.answers[2] = true;
  run_ticks(queue, stack, 80);
  EXPECT_EQ(queue.state(), QueueState::kFinished);
}

TEST(TaskQueue, PauseStepAndReset) {
  FakeStack stack;
  TaskQueue queue;
  queue.load("approval demo", load(kApproval).tasks, stack);
  queue.pause("operator");
  run_ticks(queue, stack, 5);
  EXPECT_TRUE(stack.said.empty());
  queue.step();  // exactly one task: the print
  run_ticks(queue, stack, 5);
  EXPECT_EQ(stack.said.size(), 1u);
  EXPECT_EQ(queue.state(), QueueState::kPaused);
  EXPECT_EQ(queue.snapshot().current_name, "approve");
  EXPECT_TRUE(stack.prompts.empty());
  queue.resume();
  run_ticks(queue, stack, 2);
  EXPECT_EQ(stack.prompts.size(), 1u);
  queue.reset(stack);
  EXPECT_EQ(queue.state(), QueueState::kIdle);
  EXPECT_FALSE(queue.snapshot().has_current);
  EXPECT_TRUE(queue.snapshot().history.back().cancelled);
}

TEST(TaskQueue, SequenceErrorsNameTheTask) {
  try {
    load("name: x\ntasks:\n  - {type: print, message: hi}\n  - {type: dance}\n");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("sequence.yaml:4:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("tasks[1].type"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("unknown task type \"dance\""), std::string::npos) << e.what();
  }
  EXPECT_THROW(load("name: x\ntasks:\n  - {type: delay, seconds: -1}\n"), ConfigError);
  EXPECT_THROW(load("name: x\ntasks: []\n"), ConfigError);
}

TEST(TaskQueue, ShippedSequencesLoad) {
  for (const char* name : {"walk_to_goal_with_approval", "continuous_walking"}) {
    const Sequence s = load_sequence(Config::load(std::string(FOOTHOLD_SOURCE_DIR) + "/config/tasks/" + name + ".yaml"),
                                     SequenceDefaults{});
    EXPECT_FALSE(s.tasks.empty()) << name;
  }
}

}  // namespace
}  // namespace foothold::task_executor
