// Exec strings as the deputy runs them: words, quotes, NAME=VALUE prefixes, ${VAR}.
#include <gtest/gtest.h>

#include <map>

#include "foothold/procman/exec_string.hpp"

using namespace foothold::procman;

namespace {

VariableLookup vars(std::map<std::string, std::string> values) {
  return [values](const std::string& name) -> std::optional<std::string> {
    auto it = values.find(name);
    if (it == values.end()) return std::nullopt;
    return it->second;
  };
}

using Words = std::vector<std::string>;

}  // namespace

TEST(ProcmanExecString, SplitsOnBlanks) {
  const ExecLine l = parse_exec_string("  sleep\t 10  ", vars({}));
  EXPECT_EQ(l.argv, (Words{"sleep", "10"}));
  EXPECT_TRUE(l.environment.empty());
}

TEST(ProcmanExecString, QuotesAndEscapes) {
  const ExecLine l = parse_exec_string(R"(sh -c 'echo "$HOME" ${X}' "a b" "q\"uote\\" a\ b c"d"e)", vars({{"X", "x"}}));
  EXPECT_EQ(l.argv, (Words{"sh", "-c", "echo \"$HOME\" ${X}", "a b", "q\"uote\\", "a b", "cde"}));
}

TEST(ProcmanExecString, LeadingAssignmentsBecomeTheEnvironment) {
  const ExecLine l = parse_exec_string("FOOTHOLD_LOG=debug A_1= prog B=2 --x=y", vars({}));
  ASSERT_EQ(l.environment.size(), 2u);
  EXPECT_EQ(l.environment[0], (std::pair<std::string, std::string>{"FOOTHOLD_LOG", "debug"}));
  EXPECT_EQ(l.environment[1], (std::pair<std::string, std::string>{"A_1", ""}));
  // After the program, NAME=VALUE is an argument like any other.
  EXPECT_EQ(l.argv, (Words{"prog", "B=2", "--x=y"}));
}

TEST(ProcmanExecString, QuotedOrInvalidNamesAreNotAssignments) {
  EXPECT_EQ(parse_exec_string("'A=1' prog", vars({})).argv, (Words{"A=1", "prog"}));
  EXPECT_EQ(parse_exec_string("1A=1 prog", vars({})).argv, (Words{"1A=1", "prog"}));
  EXPECT_EQ(parse_exec_string("=1 prog", vars({})).argv, (Words{"=1", "prog"}));
  const ExecLine quoted_value = parse_exec_string("A=\"x y\" prog", vars({}));
  ASSERT_EQ(quoted_value.environment.size(), 1u);
  EXPECT_EQ(quoted_value.environment[0].second, "x y");
}

TEST(ProcmanExecString, ExpandsVariables) {
  const ExecLine l = parse_exec_string("${FOOTHOLD_BIN}/lidar-filter --config \"${FOOTHOLD_CONFIG}/l f.yaml\" $PLAIN",
                                       vars({{"FOOTHOLD_BIN", "/opt/bin"}, {"FOOTHOLD_CONFIG", "/etc/fh"}}));
  EXPECT_EQ(l.argv, (Words{"/opt/bin/lidar-filter", "--config", "/etc/fh/l f.yaml", "$PLAIN"}));
}

TEST(ProcmanExecString, ExpansionsDoNotSplitWords) {
  EXPECT_EQ(parse_exec_string("echo ${V}", vars({{"V", "a b"}})).argv, (Words{"echo", "a b"}));
}

TEST(ProcmanExecString, EarlierAssignmentsWinOverTheEnvironment) {
  const ExecLine l = parse_exec_string("DIR=/here ${DIR}/prog ${HOME}", vars({{"DIR", "/there"}, {"HOME", "/root"}}));
  EXPECT_EQ(l.argv, (Words{"/here/prog", "/root"}));
}

TEST(ProcmanExecString, ExpansionInAnAssignmentValue) {
  const ExecLine l = parse_exec_string("PATH=${BIN}:/usr/bin prog", vars({{"BIN", "/b"}}));
  ASSERT_EQ(l.environment.size(), 1u);
  EXPECT_EQ(l.environment[0].second, "/b:/usr/bin");
}

TEST(ProcmanExecString, Errors) {
  auto message = [](const std::string& text) {
    try {
      parse_exec_string(text, vars({}));
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message("${FOOTHOLD_BIN}/x"), "${FOOTHOLD_BIN} is not set");
  EXPECT_EQ(message("echo 'open"), "unterminated ' quote in exec string");
  EXPECT_EQ(message("echo \"open"), "unterminated \" quote in exec string");
  EXPECT_EQ(message("echo ${OPEN"), "unterminated ${ in exec string");
  EXPECT_EQ(message("echo ${1X}"), "bad variable name \"${1X}\" in exec string");
  EXPECT_EQ(message("echo \\"), "exec string ends with a backslash");
  EXPECT_EQ(message("   "), "exec string names no program");
  EXPECT_EQ(message("A=1 B=2"), "exec string names no program");
}
