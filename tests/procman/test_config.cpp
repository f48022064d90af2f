// The .pmd grammar: every construct, and every error with the line and column it names.
#include <gtest/gtest.h>

#include <fstream>

#include "foothold/procman/config.hpp"

using namespace foothold::procman;

namespace {

const char* kFull = R"(# the whole grammar
cmd "top" {
    exec = "FOO=1 sleep 10";
    host = "base";
}
group "perception" {
    cmd "lidar-filter" {
        exec = "${FOOTHOLD_BIN}/lidar-filter --config \"${FOOTHOLD_CONFIG}/lidar.yaml\"";
        deputy = "robot";            # deputy is host's other name
        auto_respawn = "true";
        stop_signal = 15;
        stop_time_allowed = 10;
    }
    group "stereo" {
        cmd "stereo-filter" { exec = "sleep 1"; host = "robot"; auto_respawn = "false"; }
    }
}
script "start-walking" {
    start group "perception" wait "running";
    wait ms 500;
    start cmd "top";
    wait cmd "top" status "running";
    wait group "perception/stereo" status "stopped";
    restart everything;
    run_script "other";
    stop everything;
}
script "other" { stop cmd "top" wait "stopped"; }
)";

ConfigError error_of(const std::string& text) {
  try {
    parse_config(text, "test.pmd");
  } catch (const ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << "no error for:\n" << text;
  return ConfigError("", 0, 0, "");
}

}  // namespace

TEST(ProcmanConfig, ParsesEveryConstruct) {
  const Config c = parse_config(kFull, "full.pmd");
  ASSERT_EQ(c.commands.size(), 3u);
  EXPECT_EQ(c.commands[0].name, "top");
  EXPECT_EQ(c.commands[0].exec, "FOO=1 sleep 10");
  EXPECT_EQ(c.commands[0].host, "base");
  EXPECT_EQ(c.commands[0].group, "");
  EXPECT_FALSE(c.commands[0].auto_respawn);
  EXPECT_EQ(c.commands[0].stop_signal, 2);
  EXPECT_DOUBLE_EQ(c.commands[0].stop_time_allowed_s, 7.0);
  EXPECT_EQ(c.commands[0].line, 2);

  const CommandConfig& lidar = c.commands[1];
  EXPECT_EQ(lidar.exec, "${FOOTHOLD_BIN}/lidar-filter --config \"${FOOTHOLD_CONFIG}/lidar.yaml\"");
  EXPECT_EQ(lidar.host, "robot");
  EXPECT_EQ(lidar.group, "perception");
  EXPECT_TRUE(lidar.auto_respawn);
  EXPECT_EQ(lidar.stop_signal, 15);
  EXPECT_DOUBLE_EQ(lidar.stop_time_allowed_s, 10.0);
  EXPECT_EQ(c.commands[2].group, "perception/stereo");

  EXPECT_TRUE(c.has_group("perception"));
  EXPECT_TRUE(c.has_group("perception/stereo"));
  EXPECT_FALSE(c.has_group("percep"));
  EXPECT_EQ(c.hosts(), (std::vector<std::string>{"base", "robot"}));

  ASSERT_EQ(c.scripts.size(), 2u);
  const auto& a = c.scripts[0].actions;
  ASSERT_EQ(a.size(), 8u);
  EXPECT_EQ(a[0].kind, ScriptAction::Kind::kStart);
  EXPECT_EQ(a[0].target, TargetKind::kGroup);
  EXPECT_EQ(a[0].name, "perception");
  EXPECT_EQ(a[0].wait, WaitStatus::kRunning);
  EXPECT_EQ(a[0].line, 19);
  EXPECT_EQ(a[1].kind, ScriptAction::Kind::kWaitMs);
  EXPECT_EQ(a[1].wait_ms, 500);
  EXPECT_EQ(a[2].kind, ScriptAction::Kind::kStart);
  EXPECT_EQ(a[2].target, TargetKind::kCommand);
  EXPECT_EQ(a[2].wait, WaitStatus::kNone);
  EXPECT_EQ(a[3].kind, ScriptAction::Kind::kWaitStatus);
  EXPECT_EQ(a[3].wait, WaitStatus::kRunning);
  EXPECT_EQ(a[4].target, TargetKind::kGroup);
  EXPECT_EQ(a[4].wait, WaitStatus::kStopped);
  EXPECT_EQ(a[5].kind, ScriptAction::Kind::kRestart);
  EXPECT_EQ(a[5].target, TargetKind::kEverything);
  EXPECT_EQ(a[6].kind, ScriptAction::Kind::kRunScript);
  EXPECT_EQ(a[6].name, "other");
  EXPECT_EQ(a[7].kind, ScriptAction::Kind::kStop);
  EXPECT_EQ(c.scripts[1].actions[0].wait, WaitStatus::kStopped);
}

TEST(ProcmanConfig, StringEscapes) {
  const Config c = parse_config("cmd \"e\" { exec = \"a\\\"b\\\\c\\td\\ne\\r\"; host = \"h\"; }");
  EXPECT_EQ(c.commands[0].exec, "a\"b\\c\td\ne\r");
}

TEST(ProcmanConfig, EmptyFileIsAnEmptyConfig) {
  const Config c = parse_config("# nothing\n\n");
  EXPECT_TRUE(c.commands.empty());
  EXPECT_TRUE(c.scripts.empty());
}

struct ErrorCase {
  const char* text;
  int line;
  int column;
  const char* says;
};

TEST(ProcmanConfig, EveryErrorNamesItsLineAndColumn) {
  const ErrorCase cases[] = {
      {"cmd \"a\" {\n  exec = \"x;\n}", 2, 10, "unterminated string"},
      {"cmd \"a\" { exec = \"x\\q\"; }", 1, 20, "unknown escape"},
      {"\n  @", 2, 3, "unexpected character '@'"},
      {"cmd \"a\" { exec = - ; }", 1, 18, "'-' must start a number"},
      {"command \"a\" {}", 1, 1, "expected 'cmd', 'group' or 'script'"},
      {"cmd a {}", 1, 5, "expected a string after 'cmd'"},
      {"cmd \"\" {}", 1, 5, "command name is empty"},
      {"cmd \"a\" exec", 1, 9, "expected '{' after the command name"},
      {"cmd \"a\" {\n  exec \"x\";\n}", 2, 8, "expected '=' after 'exec'"},
      {"cmd \"a\" {\n  exec = x;\n}", 2, 10, "expected a value for 'exec'"},
      {"cmd \"a\" {\n  exec = \"x\"\n  host = \"h\";\n}", 3, 3, "expected ';' after the value of 'exec'"},
      {"cmd \"a\" {\n  exec = \"x\";\n  colour = \"red\";\n}", 3, 3, "unknown attribute 'colour'"},
      {"cmd \"a\" {\n  host = \"h\";\n  deputy = \"h\";\n}", 3, 3, "given twice"},
      {"cmd \"a\" { exec = \"  \"; host = \"h\"; }", 1, 18, "exec is empty"},
      {"cmd \"a\" { exec = \"x\"; host = \"\"; }", 1, 30, "host is empty"},
      {"\ncmd \"a\" { host = \"h\"; }", 2, 1, "has no exec"},
      {"\n\ncmd \"a\" { exec = \"x\"; }", 3, 1, "has no host"},
      {"cmd \"a\" { exec = \"x\"; host = \"h\";\n auto_respawn = \"yes\"; }", 2, 17, "auto_respawn must be"},
      {"cmd \"a\" { exec = \"x\"; host = \"h\";\n stop_signal = 99; }", 2, 16, "stop_signal must be"},
      {"cmd \"a\" { exec = \"x\"; host = \"h\";\n stop_signal = \"TERM\"; }", 2, 16, "stop_signal must be a number"},
      {"cmd \"a\" { exec = \"x\"; host = \"h\";\n stop_time_allowed = -1; }", 2, 22, "stop_time_allowed must be"},
      {"cmd \"a\" { exec = \"x\"; host = \"h\";\n stop_time_allowed = 1.2.3; }", 2, 22, "must be a number"},
      {"cmd \"a\" { exec = \"x\"; host = \"h\"; }\ncmd \"a\" { exec = \"y\"; host = \"h\"; }", 2, 5,
       "already defined on line 1"},
      {"group \"g\" {\n  script \"s\" {}\n}", 2, 3, "expected 'cmd', 'group' or '}' in group \"g\""},
      {"group \"\" {}", 1, 7, "group name is empty"},
      {"group \"g\" {", 1, 12, "in group \"g\", got the end of the file"},
      {"script \"s\" {\n  launch cmd \"a\";\n}", 2, 3, "expected 'start', 'stop', 'restart', 'wait'"},
      {"script \"s\" {\n  start \"a\";\n}", 2, 9, "expected 'cmd', 'group' or 'everything' after 'start'"},
      {"script \"s\" {\n  start everything wait \"up\";\n}", 2, 25, "expected status \"running\" or \"stopped\""},
      {"script \"s\" {\n  wait ms \"5\";\n}", 2, 11, "expected a number after 'wait ms'"},
      {"script \"s\" {\n  wait ms 1.5;\n}", 2, 11, "whole number of milliseconds"},
      {"script \"s\" {\n  wait everything state \"running\";\n}", 2, 19, "expected 'status' in a wait"},
      {"script \"s\" {\n  stop everything\n}", 3, 1, "expected ';' after the script action"},
      {"script \"\" {}", 1, 8, "script name is empty"},
      {"script \"s\" {}\nscript \"s\" {}", 2, 8, "script \"s\" is already defined on line 1"},
      {"script \"s\" {\n  start cmd \"nope\";\n}", 2, 3, "no command \"nope\""},
      {"script \"s\" {\n\n  wait group \"nope\" status \"running\";\n}", 3, 3, "no group \"nope\""},
      {"script \"s\" {\n  run_script \"nope\";\n}", 2, 3, "no script \"nope\""},
      {"script \"s\" {\n  run_script \"t\";\n}\nscript \"t\" {\n  run_script \"s\";\n}", 5, 3, "makes a cycle"},
      {"script \"s\" { run_script \"s\"; }", 1, 14, "makes a cycle"},
  };
  for (const ErrorCase& c : cases) {
    const ConfigError e = error_of(c.text);
    EXPECT_EQ(e.line(), c.line) << c.text << "\n -> " << e.what();
    EXPECT_EQ(e.column(), c.column) << c.text << "\n -> " << e.what();
    EXPECT_NE(std::string(e.what()).find(c.says), std::string::npos) << c.text << "\n -> " << e.what();
    EXPECT_EQ(std::string(e.what()).rfind("test.pmd:" + std::to_string(c.line) + ":", 0), 0u) << e.what();
  }
}

TEST(ProcmanConfig, LoadConfigNamesAMissingFile) {
  try {
    load_config("/nonexistent/robot.pmd");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/robot.pmd"), std::string::npos);
  }
}

TEST(ProcmanConfig, TheStackConfigLoads) {
  const Config c = load_config(std::string(FOOTHOLD_SOURCE_DIR) + "/config/procman/foothold.pmd");
  EXPECT_EQ(c.hosts().size(), 2u);
  for (const char* name : {"atlas-bridge", "atlas-sim", "multisense-sim", "lidar-filter", "stereo-filter"})
    EXPECT_EQ(c.find_command(name) ? c.find_command(name)->host : "", "robot") << name;
  for (const char* name : {"fusion", "terrain-segmentation", "footstep-planner", "task-executor"})
    EXPECT_EQ(c.find_command(name) ? c.find_command(name)->host : "", "base") << name;
  EXPECT_NE(c.find_script("start"), nullptr);
}
