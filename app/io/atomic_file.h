// Files are written to a temporary name beside the target and renamed into place, so a reader (or
// a run killed half-way) never sees a half-written file.
#pragma once

#include <filesystem>
#include <string_view>

namespace ratchet::io {

/// Writes `content` to `path` atomically. Throws std::runtime_error with the path on failure.
void write_atomic(const std::filesystem::path& path, std::string_view content);

/// Creates `dir` (and parents) or throws std::runtime_error naming it.
void ensure_directory(const std::filesystem::path& dir);

}  // namespace ratchet::io
