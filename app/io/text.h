// Small text helpers shared by the commands: numbers that read back exactly, JSON strings, one-line
// names for CSV comments.
#pragma once

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

namespace ratchet::io::text {

/// Appends `v` with 17 significant digits, enough to read back the same double.
inline void append17(std::string& s, double v) {
  char buf[32];
  const int n = std::snprintf(buf, sizeof buf, "%.17g", v);
  s.append(buf, static_cast<std::size_t>(n));
}

inline std::string format(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

/// A JSON number: %.17g, or null where JSON has no number (NaN, infinity).
inline std::string json_number(double v) {
  std::string s;
  if (!std::isfinite(v)) return "null";
  append17(s, v);
  return s;
}

inline std::string json_string(std::string_view text) {
  std::string s = "\"";
  for (const char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    if (c == '"' || c == '\\') {
      s += '\\', s += ch;
    } else if (c == '\n') {
      s += "\\n";
    } else if (c == '\t') {
      s += "\\t";
    } else if (c == '\r') {
      s += "\\r";
    } else if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      s += buf;
    } else {
      s += ch;
    }
  }
  return s + '"';
}

/// FNV-1a (64 bits) of `bytes`, continuing from `h`: a digest for cache keys, not a checksum
/// against tampering.
inline std::uint64_t fnv1a(std::string_view bytes, std::uint64_t h = 1469598103934665603ull) {
  for (const char c : bytes) h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ull;
  return h;
}

/// The fields of a comma-separated line, empty ones kept ("a,,b" is three; "" is one).
inline std::vector<std::string> split_commas(std::string_view line) {
  std::vector<std::string> out;
  for (std::size_t at = 0;;) {
    const std::size_t comma = line.find(',', at);
    out.emplace_back(line.substr(at, comma == std::string_view::npos ? std::string_view::npos : comma - at));
    if (comma == std::string_view::npos) return out;
    at = comma + 1;
  }
}

inline std::string hex(std::uint64_t h) {
  char buf[24];
  std::snprintf(buf, sizeof buf, "0x%016" PRIx64, h);
  return buf;
}

/// The scene name for a CSV comment line: control characters (a name may hold a newline) as spaces.
inline std::string one_line(std::string_view text) {
  std::string s(text);
  for (char& c : s)
    if (static_cast<unsigned char>(c) < 0x20) c = ' ';
  return s;
}

/// A duration as h:mm:ss.
inline std::string clock_time(double seconds) {
  const auto s = static_cast<long long>(std::max(0.0, seconds) + 0.5);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%lld:%02lld:%02lld", s / 3600, s / 60 % 60, s % 60);
  return buf;
}

/// `v` with 17 significant digits.
inline std::string g17(double v) {
  std::string s;
  append17(s, v);
  return s;
}

}  // namespace ratchet::io::text
