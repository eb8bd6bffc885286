// Test helper: an independent evaluator for explain() formulas: p<i>, TRUE, FALSE, NOT, AND,
// OR, parentheses (precedence NOT > AND > OR).
#pragma once
#include <cctype>
#include <stdexcept>
#include <string>

namespace hilorl_test {

class Formula {
 public:
  explicit Formula(std::string text) : s_(std::move(text)) {}
  // Evaluate on crisp inputs x (x[i] > 0.5 is true).
  bool eval(const double* x) {
    x_ = x;
    pos_ = 0;
    bool v = parse_or();
    skip();
    if (pos_ != s_.size()) throw std::runtime_error("trailing text at " + std::to_string(pos_) + " in " + s_);
    return v;
  }

 private:
  void skip() {
    while (pos_ < s_.size() && s_[pos_] == ' ') ++pos_;
  }
  bool word(const char* w) {
    skip();
    size_t n = std::char_traits<char>::length(w);
    if (s_.compare(pos_, n, w) == 0 && (pos_ + n == s_.size() || !std::isalnum(static_cast<unsigned char>(s_[pos_ + n])))) {
      pos_ += n;
      return true;
    }
    return false;
  }
  bool parse_or() {
    bool v = parse_and();
    while (word("OR")) v = parse_and() || v;
    return v;
  }
  bool parse_and() {
    bool v = parse_not();
    while (word("AND")) v = parse_not() && v;
    return v;
  }
  bool parse_not() {
    if (word("NOT")) return !parse_not();
    return parse_atom();
  }
  bool parse_atom() {
    skip();
    if (pos_ < s_.size() && s_[pos_] == '(') {
      ++pos_;
      bool v = parse_or();
      skip();
      if (pos_ >= s_.size() || s_[pos_] != ')') throw std::runtime_error("missing ) in " + s_);
      ++pos_;
      return v;
    }
    if (word("TRUE")) return true;
    if (word("FALSE")) return false;
    if (pos_ < s_.size() && s_[pos_] == 'p') {
      size_t end = pos_ + 1;
      while (end < s_.size() && std::isdigit(static_cast<unsigned char>(s_[end]))) ++end;
      if (end == pos_ + 1) throw std::runtime_error("bad atom in " + s_);
      int i = std::stoi(s_.substr(pos_ + 1, end - pos_ - 1));
      pos_ = end;
      return x_[i] > 0.5;
    }
    throw std::runtime_error("unexpected text at " + std::to_string(pos_) + " in " + s_);
  }
  std::string s_;
  size_t pos_ = 0;
  const double* x_ = nullptr;
};

}  // namespace hilorl_test
