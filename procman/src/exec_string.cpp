#include "foothold/procman/exec_string.hpp"

#include <cctype>
#include <cstdlib>
#include <stdexcept>

namespace foothold::procman {

VariableLookup environment_lookup() {
  return [](const std::string& name) -> std::optional<std::string> {
    const char* value = std::getenv(name.c_str());
    if (!value) return std::nullopt;
    return std::string(value);
  };
}

namespace {

bool is_name_start(char c) { return std::isalpha(static_cast<unsigned char>(c)) || c == '_'; }
bool is_name_char(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }

class Splitter {
 public:
  Splitter(const std::string& text, const VariableLookup& lookup) : text_(text), lookup_(lookup) {}

  ExecLine run() {
    ExecLine& out = out_;
    for (;;) {
      while (pos_ < text_.size() && std::isblank(static_cast<unsigned char>(text_[pos_]))) ++pos_;
      if (pos_ >= text_.size()) break;
      std::string word;
      // Index of the first '=' when everything before it is an unquoted variable name.
      std::size_t assign_at = std::string::npos;
      bool name_so_far = true;
      while (pos_ < text_.size() && !std::isblank(static_cast<unsigned char>(text_[pos_]))) {
        const char c = text_[pos_];
        if (c == '\'') {
          name_so_far = false;
          const std::size_t end = text_.find('\'', pos_ + 1);
          if (end == std::string::npos) throw std::invalid_argument("unterminated ' quote in exec string");
          word.append(text_, pos_ + 1, end - pos_ - 1);
          pos_ = end + 1;
        } else if (c == '"') {
          name_so_far = false;
          read_double_quoted(&word);
        } else if (c == '\\') {
          name_so_far = false;
          if (pos_ + 1 >= text_.size()) throw std::invalid_argument("exec string ends with a backslash");
          word += text_[pos_ + 1];
          pos_ += 2;
        } else if (c == '$' && pos_ + 1 < text_.size() && text_[pos_ + 1] == '{') {
          name_so_far = false;
          word += expand();
        } else {
          if (c == '=' && name_so_far && assign_at == std::string::npos && !word.empty()) {
            assign_at = word.size();
            name_so_far = false;
          } else if (name_so_far && !(word.empty() ? is_name_start(c) : is_name_char(c))) {
            name_so_far = false;
          }
          word += c;
          ++pos_;
        }
      }
      if (out.argv.empty() && assign_at != std::string::npos) {
        out.environment.emplace_back(word.substr(0, assign_at), word.substr(assign_at + 1));
      } else {
        out.argv.push_back(std::move(word));
      }
    }
    if (out.argv.empty()) throw std::invalid_argument("exec string names no program");
    return std::move(out_);
  }

 private:
  void read_double_quoted(std::string* word) {
    ++pos_;
    for (;;) {
      if (pos_ >= text_.size()) throw std::invalid_argument("unterminated \" quote in exec string");
      const char c = text_[pos_];
      if (c == '"') {
        ++pos_;
        return;
      }
      if (c == '\\' && pos_ + 1 < text_.size() &&
          (text_[pos_ + 1] == '"' || text_[pos_ + 1] == '\\' || text_[pos_ + 1] == '$')) {
        *word += text_[pos_ + 1];
        pos_ += 2;
      } else if (c == '$' && pos_ + 1 < text_.size() && text_[pos_ + 1] == '{') {
        *word += expand();
      } else {
        *word += c;
        ++pos_;
      }
    }
  }

  std::string expand() {
    const std::size_t end = text_.find('}', pos_ + 2);
    if (end == std::string::npos) throw std::invalid_argument("unterminated ${ in exec string");
    const std::string name = text_.substr(pos_ + 2, end - pos_ - 2);
    bool valid = !name.empty() && is_name_start(name[0]);
    for (char c : name) valid = valid && is_name_char(c);
    if (!valid) throw std::invalid_argument("bad variable name \"${" + name + "}\" in exec string");
    pos_ = end + 1;
    for (auto it = out_.environment.rbegin(); it != out_.environment.rend(); ++it)
      if (it->first == name) return it->second;
    if (auto value = lookup_(name)) return *value;
    throw std::invalid_argument("${" + name + "} is not set");
  }

  const std::string& text_;
  const VariableLookup& lookup_;
  std::size_t pos_ = 0;
  ExecLine out_;
};

}  // namespace

ExecLine parse_exec_string(const std::string& exec_str, const VariableLookup& lookup) {
  Splitter splitter(exec_str, lookup);
  return splitter.run();
}

}  // namespace foothold::procman
