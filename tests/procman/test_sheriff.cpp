// The sheriff's model and script engine. Pure cases use hand-written deputy reports; the
// others close the loop through a real DeputyCore in this process (no LCM): orders go
// straight to the core, its reports straight back to the model.
#include <gtest/gtest.h>

#include "foothold/procman/config.hpp"
#include "foothold/procman/deputy_core.hpp"
#include "foothold/procman/script_engine.hpp"
#include "foothold/procman/sheriff_model.hpp"

using namespace foothold::procman;

namespace {

const std::string kHelper = std::string(FOOTHOLD_BINARY_DIR) + "/bin/procman-test-helper";

const char* kPmd = R"(
group "g" {
  cmd "a" { exec = "sleep 100"; host = "local"; }
  group "sub" { cmd "b" { exec = "sleep 100"; host = "local"; } }
}
cmd "crash" { exec = "${PMTEST_NEVER_SET}/crash"; host = "local"; }
cmd "remote" { exec = "sleep 100"; host = "elsewhere"; }
script "up" {
  start group "g" wait "running";
  wait ms 200;
  stop cmd "a" wait "stopped";
  run_script "again";
}
script "again" { start everything; wait group "g/sub" status "running"; }
script "crashy" { start cmd "crash" wait "running"; }
script "far" { start cmd "remote" wait "running"; }
script "mixed" { restart group "g" wait "running"; stop group "g/sub"; wait cmd "b" status "stopped"; }
)";

CommandReport reported(int32_t id, const std::string& name, pid_t pid, int32_t runid, int exit_code = 0) {
  CommandReport r;
  r.sheriff_id = id;
  r.spec.name = name;
  r.pid = pid;
  r.actual_runid = runid;
  r.exit_code = exit_code;
  return r;
}

DeputyReport report(const std::string& host, std::vector<CommandReport> commands) {
  DeputyReport r;
  r.host = host;
  r.host_report.commands = std::move(commands);
  return r;
}

}  // namespace

namespace foothold::procman {
void PrintTo(CommandStatus s, std::ostream* os) { *os << to_string(s); }
void PrintTo(ScriptRunner::State s, std::ostream* os) {
  *os << (s == ScriptRunner::State::kRunning ? "running" : s == ScriptRunner::State::kDone ? "done" : "failed");
}
}  // namespace foothold::procman

namespace {

const SheriffCommand& find(const SheriffModel& m, const std::string& name) {
  for (const SheriffCommand& c : m.commands())
    if (c.config.name == name) return c;
  throw std::runtime_error("no " + name);
}

// A model and a deputy core wired together, as the two executables are over LCM.
class Loop {
 public:
  explicit Loop(const Config& config) : config_(config), model_(config), core_(DeputyOptions::Defaults(), nullptr) {}

  void cycle() {
    if (auto orders = model_.orders_for("local")) core_.set_orders(*orders);
    core_.poll(0.005);
    model_.on_report(report_of(core_), monotonic_s());
  }
  static DeputyReport report_of(DeputyCore& core) {
    DeputyReport r;
    r.host = "local";
    r.host_report = core.report();
    return r;
  }
  ScriptRunner::State run(ScriptRunner* script, double timeout_s) {
    const double until = monotonic_s() + timeout_s;
    while (monotonic_s() < until) {
      cycle();
      if (script->step(&model_, monotonic_s()) != ScriptRunner::State::kRunning) break;
    }
    return script->state();
  }
  CommandStatus status(const std::string& name) { return model_.status(find(model_, name), monotonic_s()); }

  const Config& config_;
  SheriffModel model_;
  DeputyCore core_;
};

}  // namespace

TEST(ProcmanSheriffModel, SendsNoOrdersBeforeHearingFromADeputy) {
  const Config config = parse_config(kPmd);
  SheriffModel m(config);
  m.start(TargetKind::kEverything, "");
  EXPECT_FALSE(m.orders_for("local"));
  EXPECT_EQ(m.status(find(m, "a"), 0), CommandStatus::kUnknown);
  m.on_report(report("local", {}), 0);
  auto orders = m.orders_for("local");
  ASSERT_TRUE(orders);
  ASSERT_EQ(orders->size(), 3u);  // a, b, crash: not "remote"
  for (const Order& o : *orders) {
    EXPECT_EQ(o.desired_runid, 1);  // the start given before adoption
    EXPECT_FALSE(o.force_quit);
  }
  EXPECT_NE((*orders)[0].sheriff_id, (*orders)[1].sheriff_id);
  EXPECT_EQ(m.status(find(m, "a"), 0), CommandStatus::kStarting);
}

TEST(ProcmanSheriffModel, RunIdArithmetic) {
  const Config config = parse_config(kPmd);
  SheriffModel m(config);
  m.on_report(report("local", {}), 0);
  const int32_t id = find(m, "a").sheriff_id;
  const uint64_t r0 = m.revision();
  m.start(TargetKind::kCommand, "a");
  EXPECT_EQ(find(m, "a").desired_runid, 1);
  EXPECT_GT(m.revision(), r0);
  m.on_report(report("local", {reported(id, "a", 500, 1)}), 0.1);
  EXPECT_EQ(m.status(find(m, "a"), 0.1), CommandStatus::kRunning);
  const uint64_t r1 = m.revision();
  m.start(TargetKind::kCommand, "a");  // already running: no change, no restart
  EXPECT_EQ(find(m, "a").desired_runid, 1);
  EXPECT_EQ(m.revision(), r1);
  m.restart(TargetKind::kCommand, "a");
  EXPECT_EQ(find(m, "a").desired_runid, 2);
  EXPECT_EQ(m.status(find(m, "a"), 0.1), CommandStatus::kRestarting);
  m.on_report(report("local", {reported(id, "a", 501, 2)}), 0.2);
  EXPECT_EQ(find(m, "a").restarts, 1);
  m.stop(TargetKind::kGroup, "g");
  EXPECT_TRUE(find(m, "a").force_quit);
  EXPECT_TRUE(find(m, "b").force_quit);
  EXPECT_FALSE(find(m, "crash").force_quit);
  EXPECT_EQ(m.status(find(m, "a"), 0.2), CommandStatus::kStopping);
  m.on_report(report("local", {reported(id, "a", 0, 2, 2)}), 0.3);
  // Dying of the stop signal it was sent is no error.
  EXPECT_EQ(m.status(find(m, "a"), 0.3), CommandStatus::kStopped);
  m.start(TargetKind::kCommand, "a");
  EXPECT_EQ(find(m, "a").desired_runid, 3);
  EXPECT_FALSE(find(m, "a").force_quit);
  EXPECT_EQ(m.status(find(m, "a"), 0.3), CommandStatus::kStarting);
  m.on_report(report("local", {reported(id, "a", 0, 3, 1 << 8)}), 0.4);  // it ran and failed
  EXPECT_EQ(m.status(find(m, "a"), 0.4), CommandStatus::kStoppedError);
  EXPECT_THROW(m.start(TargetKind::kCommand, "nope"), std::invalid_argument);
  EXPECT_THROW(m.stop(TargetKind::kGroup, "nope"), std::invalid_argument);
}

TEST(ProcmanSheriffModel, AdoptsWhatAnEarlierSheriffStarted) {
  const Config config = parse_config(kPmd);
  SheriffModel m(config);
  m.on_report(report("local", {reported(7, "a", 900, 4), reported(9, "b", 0, 2, 0), reported(3, "old", 800, 1)}), 0);
  EXPECT_EQ(find(m, "a").sheriff_id, 7);
  EXPECT_EQ(find(m, "a").desired_runid, 4);
  EXPECT_EQ(find(m, "b").sheriff_id, 9);
  EXPECT_EQ(m.status(find(m, "a"), 0), CommandStatus::kRunning);
  EXPECT_EQ(m.status(find(m, "b"), 0), CommandStatus::kStopped);
  EXPECT_GT(find(m, "crash").sheriff_id, 9);  // new ids do not collide with the deputy's
  auto orders = m.orders_for("local");
  ASSERT_TRUE(orders);
  for (const Order& o : *orders) EXPECT_NE(o.spec.name, "old");  // not in this config: the deputy drops it
}

TEST(ProcmanSheriffModel, ADeputyThatStopsReportingBecomesUnknown) {
  const Config config = parse_config(kPmd);
  SheriffModel m(config);
  m.on_report(report("local", {}), 0);
  m.on_report(report("local", {reported(find(m, "a").sheriff_id, "a", 5, 0)}), 1);
  EXPECT_EQ(m.status(find(m, "a"), 5.9), CommandStatus::kRunning);
  EXPECT_EQ(m.status(find(m, "a"), 6.1), CommandStatus::kUnknown);
  EXPECT_FALSE(m.deputy_alive("local", 6.1));
}

TEST(ProcmanScript, RunsActionsWaitsAndNestedScriptsInOrder) {
  const Config config = parse_config(kPmd);
  Loop loop(config);
  ScriptRunner script(config, "up", ScriptOptions{10.0});
  const double t0 = monotonic_s();
  // Holds at the first wait until the deputy reports both running.
  ASSERT_EQ(script.step(&loop.model_, t0), ScriptRunner::State::kRunning);
  EXPECT_NE(script.current().find("start group \"g\" wait \"running\""), std::string::npos) << script.current();
  EXPECT_EQ(loop.status("a"), CommandStatus::kUnknown);
  EXPECT_EQ(loop.run(&script, 10.0), ScriptRunner::State::kDone) << script.failure();
  EXPECT_GE(monotonic_s() - t0, 0.2);  // wait ms 200
  // "again" started everything after "a" was stopped: "a" runs again, "b" never stopped.
  loop.model_.on_report(Loop::report_of(loop.core_), monotonic_s());
  const SheriffCommand& a = find(loop.model_, "a");
  EXPECT_EQ(a.desired_runid, 2);
  EXPECT_EQ(find(loop.model_, "b").desired_runid, 1);
  EXPECT_EQ(loop.status("b"), CommandStatus::kRunning);
  loop.core_.stop_all();
}

TEST(ProcmanScript, RestartThenStopWithinOneScript) {
  const Config config = parse_config(kPmd);
  Loop loop(config);
  ScriptRunner up(config, "again", ScriptOptions{10.0});
  ASSERT_EQ(loop.run(&up, 10.0), ScriptRunner::State::kDone) << up.failure();
  ASSERT_TRUE(loop.core_.reconciler().find(find(loop.model_, "b").sheriff_id));
  for (int i = 0; i < 20 && loop.status("a") != CommandStatus::kRunning; ++i) loop.cycle();
  const pid_t before = find(loop.model_, "a").last.pid;
  ScriptRunner mixed(config, "mixed", ScriptOptions{10.0});
  ASSERT_EQ(loop.run(&mixed, 10.0), ScriptRunner::State::kDone) << mixed.failure();
  EXPECT_EQ(loop.status("b"), CommandStatus::kStopped);
  EXPECT_EQ(loop.status("a"), CommandStatus::kRunning);
  EXPECT_NE(find(loop.model_, "a").last.pid, before);  // restarted, not left alone
  loop.core_.stop_all();
}

TEST(ProcmanScript, TimesOutNamingTheCommandItWaitedFor) {
  const Config config = parse_config(kPmd);
  Loop loop(config);
  ScriptRunner script(config, "crashy", ScriptOptions{0.5});
  const double t0 = monotonic_s();
  EXPECT_EQ(loop.run(&script, 5.0), ScriptRunner::State::kFailed);
  EXPECT_NEAR(monotonic_s() - t0, 0.5, 0.1);
  EXPECT_NE(script.failure().find("timed out after 0.5 s"), std::string::npos) << script.failure();
  EXPECT_NE(script.failure().find("start cmd \"crash\" wait \"running\""), std::string::npos) << script.failure();
  EXPECT_NE(script.failure().find("\"crash\" on local is stopped (error)"), std::string::npos) << script.failure();
}

TEST(ProcmanScript, ADeputyThatNeverAnswersIsATimeout) {
  const Config config = parse_config(kPmd);
  Loop loop(config);
  ScriptRunner script(config, "far", ScriptOptions{0.3});
  EXPECT_EQ(loop.run(&script, 5.0), ScriptRunner::State::kFailed);
  EXPECT_NE(script.failure().find("\"remote\" on elsewhere is unknown"), std::string::npos) << script.failure();
}

TEST(ProcmanScript, ASecondSheriffTakesOverWithoutRestartingAnything) {
  const Config config = parse_config(kPmd);
  Loop loop(config);
  ScriptRunner up(config, "again", ScriptOptions{10.0});
  ASSERT_EQ(loop.run(&up, 10.0), ScriptRunner::State::kDone) << up.failure();
  for (int i = 0; i < 20 && loop.status("a") != CommandStatus::kRunning; ++i) loop.cycle();
  const pid_t a = find(loop.model_, "a").last.pid;
  const pid_t b = find(loop.model_, "b").last.pid;
  ASSERT_GT(a, 0);

  // The first sheriff is gone (its model dropped); a new one starts from the deputy's report.
  SheriffModel second(config);
  for (int i = 0; i < 50; ++i) {
    second.on_report(Loop::report_of(loop.core_), monotonic_s());
    if (auto orders = second.orders_for("local")) loop.core_.set_orders(*orders);
    loop.core_.poll(0.005);
  }
  second.on_report(Loop::report_of(loop.core_), monotonic_s());
  EXPECT_EQ(find(second, "a").last.pid, a);
  EXPECT_EQ(find(second, "b").last.pid, b);
  EXPECT_EQ(second.status(find(second, "a"), monotonic_s()), CommandStatus::kRunning);
  loop.core_.stop_all();
}
