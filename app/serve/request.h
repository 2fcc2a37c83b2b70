// Parsing what the browser sends: a pointer event as a flat JSON object or as form fields, and
// the integer query parameters of /frame. Everything is checked; a bad request is a one-line reason
// (the handler answers 400 with it).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <string_view>

#include "ratchet/sim/core/result.h"
#include "serve/exchange.h"

namespace ratchet::app::serve {

/// A flat JSON object of numbers, strings, booleans and nulls (no nesting), as text values: a
/// string's unescaped text, a number's literal, "true" / "false" / "null".
Result<std::map<std::string, std::string>> parse_flat_json(std::string_view text);

/// A pointer event from its fields: type = move | down | up | wheel | leave; x, y (frame pixels,
/// finite, |x|, |y| ≤ 1e5; not needed for leave); button (0 = primary, the default; others are
/// refused); wheel = dy steps for type wheel (|dy| ≤ 100).
Result<InputEvent> input_event(const std::map<std::string, std::string>& fields);

/// A non-negative decimal integer below 2^63, nothing else.
Result<std::uint64_t> parse_count(std::string_view text);

}  // namespace ratchet::app::serve
