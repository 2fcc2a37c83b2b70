// Request parsing (serve/request.h).
#include "serve/request.h"

#include <cctype>
#include <cmath>
#include <cstdlib>

namespace ratchet::app::serve {

namespace {

class JsonReader {
 public:
  explicit JsonReader(std::string_view s) : s_(s) {}

  Result<std::map<std::string, std::string>> object() {
    std::map<std::string, std::string> out;
    space();
    if (!eat('{')) return fail("expected '{'");
    space();
    if (eat('}')) return end(std::move(out));
    while (true) {
      space();
      std::string key;
      if (!string(key)) return fail("expected a string key");
      space();
      if (!eat(':')) return fail("expected ':' after key \"" + key + "\"");
      space();
      std::string value;
      if (!scalar(value))
        return fail("the value of \"" + key + "\" is not a number, string, boolean or null");
      if (out.count(key)) return fail("key \"" + key + "\" appears twice");
      out.emplace(std::move(key), std::move(value));
      space();
      if (eat('}')) return end(std::move(out));
      if (!eat(',')) return fail("expected ',' or '}'");
    }
  }

 private:
  Result<std::map<std::string, std::string>> fail(const std::string& why) const {
    return Result<std::map<std::string, std::string>>::failure("bad JSON at byte " + std::to_string(at_) +
                                                               ": " + why);
  }
  Result<std::map<std::string, std::string>> end(std::map<std::string, std::string> out) {
    space();
    if (at_ != s_.size()) return fail("text after the object");
    return out;
  }
  void space() {
    while (at_ < s_.size() && (s_[at_] == ' ' || s_[at_] == '\t' || s_[at_] == '\n' || s_[at_] == '\r'))
      ++at_;
  }
  bool eat(char c) {
    if (at_ < s_.size() && s_[at_] == c) return ++at_, true;
    return false;
  }
  bool literal(std::string_view word) {
    if (s_.substr(at_, word.size()) != word) return false;
    at_ += word.size();
    return true;
  }
  // A string; \uXXXX escapes of ASCII only (pointer events need nothing else).
  bool string(std::string& out) {
    if (!eat('"')) return false;
    while (at_ < s_.size()) {
      const char c = s_[at_++];
      if (c == '"') return true;
      if (static_cast<unsigned char>(c) < 0x20) return false;
      if (c != '\\') {
        out += c;
        continue;
      }
      if (at_ >= s_.size()) return false;
      const char e = s_[at_++];
      switch (e) {
        case '"':
        case '\\':
        case '/':
          out += e;
          break;
        case 'n':
          out += '\n';
          break;
        case 't':
          out += '\t';
          break;
        case 'r':
          out += '\r';
          break;
        case 'b':
          out += '\b';
          break;
        case 'f':
          out += '\f';
          break;
        case 'u': {
          if (at_ + 4 > s_.size()) return false;
          unsigned v = 0;
          for (int k = 0; k < 4; ++k) {
            const char h = s_[at_++];
            if (!std::isxdigit(static_cast<unsigned char>(h))) return false;
            v = v * 16 + static_cast<unsigned>(std::isdigit(static_cast<unsigned char>(h))
                                                   ? h - '0'
                                                   : std::tolower(h) - 'a' + 10);
          }
          if (v >= 0x80) return false;
          out += static_cast<char>(v);
          break;
        }
        default:
          return false;
      }
    }
    return false;
  }
  // JSON's number grammar: -?(0|[1-9][0-9]*)(\.[0-9]+)?([eE][+-]?[0-9]+)?
  bool number(std::string& out) {
    const std::size_t from = at_;
    eat('-');
    const auto digits = [&] {
      const std::size_t d = at_;
      while (at_ < s_.size() && std::isdigit(static_cast<unsigned char>(s_[at_]))) ++at_;
      return at_ > d;
    };
    if (eat('0')) {
    } else if (!digits()) {
      return false;
    }
    if (eat('.') && !digits()) return false;
    if (at_ < s_.size() && (s_[at_] == 'e' || s_[at_] == 'E')) {
      ++at_;
      if (!eat('+')) eat('-');
      if (!digits()) return false;
    }
    out = std::string(s_.substr(from, at_ - from));
    return true;
  }
  bool scalar(std::string& out) {
    if (at_ >= s_.size()) return false;
    const char c = s_[at_];
    if (c == '"') return string(out);
    if (c == '-' || std::isdigit(static_cast<unsigned char>(c))) return number(out);
    for (std::string_view w : {"true", "false", "null"})
      if (literal(w)) return out = std::string(w), true;
    return false;
  }

  std::string_view s_;
  std::size_t at_ = 0;
};

// A finite number within ±limit.
Result<double> field_number(const std::map<std::string, std::string>& f, const std::string& key,
                            double limit) {
  const auto it = f.find(key);
  if (it == f.end()) return Result<double>::failure("missing field \"" + key + "\"");
  const std::string& s = it->second;
  char* end = nullptr;
  const double v = s.empty() ? NAN : std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size() || !std::isfinite(v) || std::abs(v) > limit)
    return Result<double>::failure("field \"" + key + "\" must be a number within ±" +
                                   std::to_string(static_cast<long>(limit)) + ", got \"" + s.substr(0, 40) +
                                   "\"");
  return v;
}

}  // namespace

Result<std::map<std::string, std::string>> parse_flat_json(std::string_view text) {
  return JsonReader(text).object();
}

Result<InputEvent> input_event(const std::map<std::string, std::string>& f) {
  using Kind = InputEvent::Kind;
  const auto fail = [](const std::string& why) { return Result<InputEvent>::failure(why); };
  const auto type = f.find("type");
  if (type == f.end()) return fail("missing field \"type\" (move, down, up, wheel or leave)");
  InputEvent e;
  if (type->second == "move")
    e.kind = Kind::kMove;
  else if (type->second == "down")
    e.kind = Kind::kDown;
  else if (type->second == "up")
    e.kind = Kind::kUp;
  else if (type->second == "wheel")
    e.kind = Kind::kWheel;
  else if (type->second == "leave")
    e.kind = Kind::kLeave;
  else
    return fail("field \"type\" must be move, down, up, wheel or leave, got \"" + type->second.substr(0, 40) +
                "\"");
  if (const auto b = f.find("button"); b != f.end() && b->second != "0")
    return fail("field \"button\": only the primary button (0) is used, got \"" + b->second.substr(0, 40) +
                "\"");
  if (e.kind == Kind::kLeave) return e;
  const Result<double> x = field_number(f, "x", 1e5), y = field_number(f, "y", 1e5);
  if (!x) return fail(x.error());
  if (!y) return fail(y.error());
  e.x = x.value(), e.y = y.value();
  if (e.kind == Kind::kWheel) {
    const Result<double> dy = field_number(f, "dy", 100.0);
    if (!dy) return fail(dy.error());
    e.wheel = dy.value();
  }
  return e;
}

Result<std::uint64_t> parse_count(std::string_view text) {
  if (text.empty() || text.size() > 18)
    return Result<std::uint64_t>::failure("not a count: \"" + std::string(text.substr(0, 40)) + "\"");
  std::uint64_t v = 0;
  for (const char c : text) {
    if (c < '0' || c > '9')
      return Result<std::uint64_t>::failure("not a count: \"" + std::string(text.substr(0, 40)) + "\"");
    v = v * 10 + static_cast<std::uint64_t>(c - '0');
  }
  return v;
}

}  // namespace ratchet::app::serve
