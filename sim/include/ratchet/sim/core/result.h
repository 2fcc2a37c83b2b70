// A value or a reason why there is none: what geometry constructors return instead of throwing or
// handing back a silently wrong object (Box2D's b2ComputeHull returns an empty hull the same way).
#pragma once

#include <cassert>
#include <optional>
#include <string>
#include <utility>

namespace ratchet {

template <class T>
class Result {
 public:
  Result(T value) : value_(std::move(value)) {}  // NOLINT: implicit on purpose
  static Result failure(std::string why) {
    Result r;
    r.error_ = std::move(why);
    return r;
  }
  bool ok() const { return value_.has_value(); }
  explicit operator bool() const { return ok(); }
  const T& value() const& {
    assert(ok() && "Result::value() on a failure");
    return *value_;
  }
  T&& value() && {
    assert(ok() && "Result::value() on a failure");
    return std::move(*value_);
  }
  const std::string& error() const { return error_; }

 private:
  Result() = default;
  std::optional<T> value_;
  std::string error_;
};

}  // namespace ratchet
