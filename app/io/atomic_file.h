// Files are written to a temporary name beside the target and renamed into place, so a reader (or
// a run killed half-way) never sees a half-written file. A file that grows during a run is an
// AppendFile: appended to under a working name, made durable at sync points, and published under
// its final name (a copy at a sync point, a rename at the end).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace ratchet::io {

/// Writes `content` to `path` atomically. Throws std::runtime_error with the path on failure.
void write_atomic(const std::filesystem::path& path, std::string_view content);

/// Copies the first `bytes` bytes of `src` to `dst` atomically. Throws std::runtime_error.
void copy_atomic(const std::filesystem::path& src, const std::filesystem::path& dst, std::uintmax_t bytes);

/// The whole content of `path`. Throws std::runtime_error naming it.
std::string read_file(const std::filesystem::path& path);

/// Creates `dir` (and parents) or throws std::runtime_error naming it.
void ensure_directory(const std::filesystem::path& dir);

/// A file opened for appending, buffered in memory between sync points. Throws std::runtime_error.
class AppendFile {
 public:
  /// Opens `path` for appending, creating it if needed.
  explicit AppendFile(std::filesystem::path path);
  AppendFile(const AppendFile&) = delete;
  AppendFile& operator=(const AppendFile&) = delete;
  ~AppendFile();  ///< closes without syncing (what a killed run leaves is its last sync point and more)

  void append(std::string_view text);
  /// Writes out the buffer and fsyncs: everything appended so far is on disk. Returns the size.
  std::uintmax_t sync();
  /// The bytes appended so far, written out or still in the buffer: the size sync() will return.
  std::uintmax_t size() const { return size_ + buffer_.size(); }
  /// Syncs, closes and renames the file to `final_path`.
  void finish(const std::filesystem::path& final_path);
  const std::filesystem::path& path() const { return path_; }

 private:
  void write_out();
  std::filesystem::path path_;
  int fd_ = -1;
  std::uintmax_t size_ = 0;
  std::string buffer_;
};

}  // namespace ratchet::io
