#include "foothold/procman/config.hpp"

#include <cctype>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

namespace foothold::procman {

ConfigError::ConfigError(const std::string& source, int line, int column, const std::string& message)
    : std::runtime_error(source + ":" + std::to_string(line) + ":" + std::to_string(column) + ": " +
                         message),
      line_(line),
      column_(column),
      message_(message) {}

const char* to_string(WaitStatus status) {
  switch (status) {
    case WaitStatus::kRunning: return "running";
    case WaitStatus::kStopped: return "stopped";
    case WaitStatus::kNone: break;
  }
  return "";
}

bool group_contains(const std::string& path, const std::string& command_group) {
  if (command_group.size() < path.size()) return false;
  if (command_group.compare(0, path.size(), path) != 0) return false;
  return command_group.size() == path.size() || command_group[path.size()] == '/';
}

const CommandConfig* Config::find_command(const std::string& name) const {
  for (const auto& c : commands)
    if (c.name == name) return &c;
  return nullptr;
}

const Script* Config::find_script(const std::string& name) const {
  for (const auto& s : scripts)
    if (s.name == name) return &s;
  return nullptr;
}

bool Config::has_group(const std::string& path) const {
  for (const auto& c : commands)
    if (group_contains(path, c.group)) return true;
  return false;
}

std::vector<std::string> Config::hosts() const {
  std::vector<std::string> out;
  for (const auto& c : commands) {
    bool seen = false;
    for (const auto& h : out) seen = seen || h == c.host;
    if (!seen) out.push_back(c.host);
  }
  return out;
}

namespace {

enum class Tok { kString, kIdent, kNumber, kEquals, kSemicolon, kOpen, kClose, kEnd };

struct Token {
  Tok kind = Tok::kEnd;
  std::string text;  // string contents after escapes, identifier, or number spelling
  int line = 0;
  int column = 0;
};

const char* describe(Tok kind) {
  switch (kind) {
    case Tok::kString: return "a string";
    case Tok::kIdent: return "a keyword";
    case Tok::kNumber: return "a number";
    case Tok::kEquals: return "'='";
    case Tok::kSemicolon: return "';'";
    case Tok::kOpen: return "'{'";
    case Tok::kClose: return "'}'";
    case Tok::kEnd: return "the end of the file";
  }
  return "?";
}

std::string describe(const Token& t) {
  switch (t.kind) {
    case Tok::kString: return "string \"" + t.text + "\"";
    case Tok::kIdent: return "'" + t.text + "'";
    case Tok::kNumber: return "number " + t.text;
    default: return describe(t.kind);
  }
}

class Lexer {
 public:
  Lexer(const std::string& text, const std::string& source) : text_(text), source_(source) {}

  std::vector<Token> run() {
    std::vector<Token> out;
    for (;;) {
      skip_space_and_comments();
      Token t;
      t.line = line_;
      t.column = column_;
      if (pos_ >= text_.size()) {
        out.push_back(t);
        return out;
      }
      const char c = text_[pos_];
      if (c == '"') {
        t.kind = Tok::kString;
        t.text = read_string();
      } else if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
        t.kind = Tok::kIdent;
        while (pos_ < text_.size() &&
               (std::isalnum(static_cast<unsigned char>(text_[pos_])) || text_[pos_] == '_' ||
                text_[pos_] == '-'))
          t.text += advance();
      } else if (std::isdigit(static_cast<unsigned char>(c)) || c == '-') {
        t.kind = Tok::kNumber;
        t.text += advance();
        while (pos_ < text_.size() &&
               (std::isdigit(static_cast<unsigned char>(text_[pos_])) || text_[pos_] == '.'))
          t.text += advance();
        if (t.text == "-") fail(t.line, t.column, "'-' must start a number");
      } else if (c == '=' || c == ';' || c == '{' || c == '}') {
        t.kind = c == '=' ? Tok::kEquals : c == ';' ? Tok::kSemicolon : c == '{' ? Tok::kOpen : Tok::kClose;
        t.text = std::string(1, advance());
      } else {
        fail(line_, column_, std::string("unexpected character '") + c + "'");
      }
      out.push_back(std::move(t));
    }
  }

 private:
  [[noreturn]] void fail(int line, int column, const std::string& message) const {
    throw ConfigError(source_, line, column, message);
  }

  char advance() {
    const char c = text_[pos_++];
    if (c == '\n') {
      ++line_;
      column_ = 1;
    } else {
      ++column_;
    }
    return c;
  }

  void skip_space_and_comments() {
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (c == '#') {
        while (pos_ < text_.size() && text_[pos_] != '\n') advance();
      } else if (std::isspace(static_cast<unsigned char>(c))) {
        advance();
      } else {
        return;
      }
    }
  }

  std::string read_string() {
    const int line = line_, column = column_;
    advance();  // opening quote
    std::string out;
    for (;;) {
      if (pos_ >= text_.size()) fail(line, column, "unterminated string");
      const char c = text_[pos_];
      if (c == '"') {
        advance();
        return out;
      }
      if (c == '\n') fail(line, column, "unterminated string (strings end on their line)");
      if (c == '\\') {
        const int esc_line = line_, esc_column = column_;
        advance();
        if (pos_ >= text_.size()) fail(line, column, "unterminated string");
        const char e = advance();
        switch (e) {
          case 'n': out += '\n'; break;
          case 'r': out += '\r'; break;
          case 't': out += '\t'; break;
          case '"': out += '"'; break;
          case '\\': out += '\\'; break;
          default: fail(esc_line, esc_column, std::string("unknown escape '\\") + e + "'");
        }
        continue;
      }
      out += advance();
    }
  }

  const std::string& text_;
  const std::string& source_;
  std::size_t pos_ = 0;
  int line_ = 1;
  int column_ = 1;
};

class Parser {
 public:
  Parser(std::vector<Token> tokens, const std::string& source)
      : tokens_(std::move(tokens)), source_(source) {}

  Config run() {
    while (peek().kind != Tok::kEnd) {
      const Token& t = peek();
      if (is_word(t, "cmd")) {
        parse_cmd("");
      } else if (is_word(t, "group")) {
        parse_group("");
      } else if (is_word(t, "script")) {
        parse_script();
      } else {
        fail(t, "expected 'cmd', 'group' or 'script', got " + describe(t));
      }
    }
    check_script_references();
    return std::move(config_);
  }

 private:
  static bool is_word(const Token& t, const char* word) { return t.kind == Tok::kIdent && t.text == word; }

  [[noreturn]] void fail(const Token& t, const std::string& message) const {
    throw ConfigError(source_, t.line, t.column, message);
  }

  const Token& peek() const { return tokens_[pos_]; }
  const Token& next() {
    const Token& t = tokens_[pos_];
    if (t.kind != Tok::kEnd) ++pos_;
    return t;
  }
  const Token& expect(Tok kind, const std::string& context) {
    const Token& t = next();
    if (t.kind != kind) fail(t, std::string("expected ") + describe(kind) + " " + context + ", got " + describe(t));
    return t;
  }
  const Token& expect_word(const char* word, const std::string& context) {
    const Token& t = next();
    if (!is_word(t, word)) fail(t, std::string("expected '") + word + "' " + context + ", got " + describe(t));
    return t;
  }

  void parse_group(const std::string& parent) {
    next();  // group
    const Token& name = expect(Tok::kString, "after 'group'");
    if (name.text.empty()) fail(name, "group name is empty");
    const std::string path = parent.empty() ? name.text : parent + "/" + name.text;
    expect(Tok::kOpen, "after the group name");
    for (;;) {
      const Token& t = peek();
      if (t.kind == Tok::kClose) {
        next();
        return;
      }
      if (is_word(t, "cmd")) {
        parse_cmd(path);
      } else if (is_word(t, "group")) {
        parse_group(path);
      } else {
        fail(t, "expected 'cmd', 'group' or '}' in group \"" + path + "\", got " + describe(t));
      }
    }
  }

  void parse_cmd(const std::string& group) {
    const Token& keyword = next();
    const Token& name = expect(Tok::kString, "after 'cmd'");
    if (name.text.empty()) fail(name, "command name is empty");
    if (const CommandConfig* other = config_.find_command(name.text))
      fail(name, "command \"" + name.text + "\" is already defined on line " + std::to_string(other->line));
    CommandConfig cmd;
    cmd.name = name.text;
    cmd.group = group;
    cmd.line = keyword.line;
    expect(Tok::kOpen, "after the command name");
    std::set<std::string> seen;
    for (;;) {
      const Token& key = next();
      if (key.kind == Tok::kClose) break;
      if (key.kind != Tok::kIdent) fail(key, "expected an attribute name or '}', got " + describe(key));
      std::string canonical = key.text == "deputy" ? "host" : key.text;
      if (!seen.insert(canonical).second) fail(key, "attribute '" + key.text + "' given twice");
      expect(Tok::kEquals, "after '" + key.text + "'");
      const Token& value = next();
      if (value.kind != Tok::kString && value.kind != Tok::kNumber)
        fail(value, "expected a value for '" + key.text + "', got " + describe(value));
      expect(Tok::kSemicolon, "after the value of '" + key.text + "'");
      if (canonical == "exec") {
        cmd.exec = value.text;
        if (cmd.exec.find_first_not_of(" \t") == std::string::npos) fail(value, "exec is empty");
      } else if (canonical == "host") {
        cmd.host = value.text;
        if (cmd.host.empty()) fail(value, "host is empty");
      } else if (canonical == "auto_respawn") {
        if (value.text == "true" || value.text == "1") {
          cmd.auto_respawn = true;
        } else if (value.text == "false" || value.text == "0") {
          cmd.auto_respawn = false;
        } else {
          fail(value, "auto_respawn must be \"true\" or \"false\", got \"" + value.text + "\"");
        }
      } else if (canonical == "stop_signal") {
        const double v = number(value, "stop_signal");
        if (v != static_cast<int>(v) || v < 1 || v > 64)
          fail(value, "stop_signal must be a signal number 1..64, got " + value.text);
        cmd.stop_signal = static_cast<int>(v);
      } else if (canonical == "stop_time_allowed") {
        const double v = number(value, "stop_time_allowed");
        if (v < 0 || v > 3600) fail(value, "stop_time_allowed must be 0..3600 seconds, got " + value.text);
        cmd.stop_time_allowed_s = v;
      } else {
        fail(key, "unknown attribute '" + key.text +
                      "' (expected exec, host, deputy, auto_respawn, stop_signal, stop_time_allowed)");
      }
    }
    if (cmd.exec.empty()) fail(keyword, "command \"" + cmd.name + "\" has no exec");
    if (cmd.host.empty()) fail(keyword, "command \"" + cmd.name + "\" has no host");
    config_.commands.push_back(std::move(cmd));
  }

  double number(const Token& value, const std::string& key) {
    std::istringstream in(value.text);
    double v = 0;
    in >> v;
    if (!in || !in.eof()) fail(value, key + " must be a number, got \"" + value.text + "\"");
    return v;
  }

  WaitStatus status_word(const Token& t) {
    if (t.kind == Tok::kString && t.text == "running") return WaitStatus::kRunning;
    if (t.kind == Tok::kString && t.text == "stopped") return WaitStatus::kStopped;
    fail(t, "expected status \"running\" or \"stopped\", got " + describe(t));
  }

  void parse_target(ScriptAction* action, const char* verb) {
    const Token& t = next();
    if (is_word(t, "everything")) {
      action->target = TargetKind::kEverything;
      return;
    }
    if (is_word(t, "cmd")) {
      action->target = TargetKind::kCommand;
    } else if (is_word(t, "group")) {
      action->target = TargetKind::kGroup;
    } else {
      fail(t, std::string("expected 'cmd', 'group' or 'everything' after '") + verb + "', got " + describe(t));
    }
    action->name = expect(Tok::kString, std::string("after '") + t.text + "'").text;
  }

  void parse_script() {
    const Token& keyword = next();
    const Token& name = expect(Tok::kString, "after 'script'");
    if (name.text.empty()) fail(name, "script name is empty");
    if (const Script* other = config_.find_script(name.text))
      fail(name, "script \"" + name.text + "\" is already defined on line " + std::to_string(other->line));
    Script script;
    script.name = name.text;
    script.line = keyword.line;
    expect(Tok::kOpen, "after the script name");
    for (;;) {
      const Token& t = next();
      if (t.kind == Tok::kClose) break;
      ScriptAction action;
      action.line = t.line;
      action.column = t.column;
      if (is_word(t, "start") || is_word(t, "stop") || is_word(t, "restart")) {
        action.kind = t.text == "start" ? ScriptAction::Kind::kStart
                      : t.text == "stop" ? ScriptAction::Kind::kStop
                                         : ScriptAction::Kind::kRestart;
        parse_target(&action, t.text.c_str());
        if (is_word(peek(), "wait")) {
          next();
          action.wait = status_word(next());
        }
      } else if (is_word(t, "wait")) {
        const Token& what = next();
        if (is_word(what, "ms")) {
          action.kind = ScriptAction::Kind::kWaitMs;
          const Token& ms = expect(Tok::kNumber, "after 'wait ms'");
          const double v = number(ms, "wait ms");
          if (v < 0 || v != static_cast<int>(v) || v > 86400000)
            fail(ms, "wait ms must be a whole number of milliseconds, got " + ms.text);
          action.wait_ms = static_cast<int>(v);
        } else {
          action.kind = ScriptAction::Kind::kWaitStatus;
          --pos_;
          parse_target(&action, "wait");
          expect_word("status", "in a wait");
          action.wait = status_word(next());
        }
      } else if (is_word(t, "run_script")) {
        action.kind = ScriptAction::Kind::kRunScript;
        action.name = expect(Tok::kString, "after 'run_script'").text;
      } else {
        fail(t, "expected 'start', 'stop', 'restart', 'wait', 'run_script' or '}' in script \"" +
                    script.name + "\", got " + describe(t));
      }
      expect(Tok::kSemicolon, "after the script action");
      script.actions.push_back(std::move(action));
    }
    config_.scripts.push_back(std::move(script));
  }

  void check_script_references() const {
    for (const Script& script : config_.scripts) {
      for (const ScriptAction& a : script.actions) {
        const bool names_target = a.kind != ScriptAction::Kind::kWaitMs && a.kind != ScriptAction::Kind::kRunScript;
        if (names_target && a.target == TargetKind::kCommand && !config_.find_command(a.name))
          throw ConfigError(source_, a.line, a.column, "script \"" + script.name + "\": no command \"" + a.name + "\"");
        if (names_target && a.target == TargetKind::kGroup && !config_.has_group(a.name))
          throw ConfigError(source_, a.line, a.column, "script \"" + script.name + "\": no group \"" + a.name + "\"");
        if (a.kind == ScriptAction::Kind::kRunScript && !config_.find_script(a.name))
          throw ConfigError(source_, a.line, a.column, "script \"" + script.name + "\": no script \"" + a.name + "\"");
      }
    }
    // run_script must not recurse: a script that (indirectly) runs itself would never end.
    std::map<std::string, int> state;  // 1 visiting, 2 done
    for (const Script& script : config_.scripts) check_cycle(script, &state);
  }

  void check_cycle(const Script& script, std::map<std::string, int>* state) const {
    int& s = (*state)[script.name];
    if (s == 2) return;
    s = 1;
    for (const ScriptAction& a : script.actions) {
      if (a.kind != ScriptAction::Kind::kRunScript) continue;
      if ((*state)[a.name] == 1)
        throw ConfigError(source_, a.line, a.column,
                          "script \"" + script.name + "\": run_script \"" + a.name + "\" makes a cycle");
      check_cycle(*config_.find_script(a.name), state);
    }
    (*state)[script.name] = 2;
  }

  std::vector<Token> tokens_;
  std::size_t pos_ = 0;
  const std::string& source_;
  Config config_;
};

}  // namespace

Config parse_config(const std::string& text, const std::string& source) {
  return Parser(Lexer(text, source).run(), source).run();
}

Config load_config(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path, 0, 0, "cannot open the file");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return parse_config(buffer.str(), path);
}

}  // namespace foothold::procman
