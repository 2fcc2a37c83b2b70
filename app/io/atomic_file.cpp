#include "io/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

namespace ratchet::io {

namespace {
[[noreturn]] void fail(const std::string& what, const std::filesystem::path& p) {
  throw std::runtime_error(what + " " + p.string() + ": " + std::strerror(errno));
}

// Writes all of [data, data + size) to fd; false (errno set) on an error.
bool write_all(int fd, const char* data, std::size_t size) {
  std::size_t done = 0;
  while (done < size) {
    const ssize_t w = ::write(fd, data + done, size - done);
    if (w < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    done += static_cast<std::size_t>(w);
  }
  return true;
}

// The temporary name beside `path` that write_atomic and copy_atomic write to.
std::filesystem::path temporary_for(const std::filesystem::path& path) {
  return path.string() + ".tmp." + std::to_string(::getpid());
}

// Flushes, closes and renames the temporary `tmp` (open as fd) into `path`, or removes it and throws.
void commit(int fd, const std::filesystem::path& tmp, const std::filesystem::path& path) {
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    ::unlink(tmp.c_str());
    fail("cannot flush", tmp);
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    ::unlink(tmp.c_str());
    fail("cannot rename into", path);
  }
}

int create_temporary(const std::filesystem::path& tmp) {
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail("cannot create", tmp);
  return fd;
}
}  // namespace

void write_atomic(const std::filesystem::path& path, std::string_view content) {
  const std::filesystem::path tmp = temporary_for(path);
  const int fd = create_temporary(tmp);
  if (!write_all(fd, content.data(), content.size())) {
    const int err = errno;
    ::close(fd);
    ::unlink(tmp.c_str());
    errno = err;
    fail("cannot write", tmp);
  }
  commit(fd, tmp, path);
}

void copy_atomic(const std::filesystem::path& src, const std::filesystem::path& dst, std::uintmax_t bytes) {
  const int in = ::open(src.c_str(), O_RDONLY | O_CLOEXEC);
  if (in < 0) fail("cannot open", src);
  const std::filesystem::path tmp = temporary_for(dst);
  const int out = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (out < 0) {
    const int err = errno;
    ::close(in);
    errno = err;
    fail("cannot create", tmp);
  }
  std::vector<char> buf(1 << 20);
  std::uintmax_t left = bytes;
  while (left > 0) {
    const ssize_t r =
        ::read(in, buf.data(), static_cast<std::size_t>(std::min<std::uintmax_t>(left, buf.size())));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0 || !write_all(out, buf.data(), static_cast<std::size_t>(r))) {
      const int err = r == 0 ? EIO : errno;  // r == 0: the source is shorter than it should be
      ::close(in), ::close(out);
      ::unlink(tmp.c_str());
      errno = err;
      fail(r <= 0 ? "cannot read" : "cannot write", r <= 0 ? src : tmp);
    }
    left -= static_cast<std::uintmax_t>(r);
  }
  ::close(in);
  commit(out, tmp, dst);
}

std::string read_file(const std::filesystem::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) fail("cannot open", path);
  std::string text;
  char buf[1 << 16];
  for (;;) {
    const ssize_t r = ::read(fd, buf, sizeof buf);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) {
      const int err = errno;
      ::close(fd);
      errno = err;
      fail("cannot read", path);
    }
    if (r == 0) break;
    text.append(buf, static_cast<std::size_t>(r));
  }
  ::close(fd);
  return text;
}

void ensure_directory(const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir))
    throw std::runtime_error("cannot create directory " + dir.string() + ": " + ec.message());
}

AppendFile::AppendFile(std::filesystem::path path) : path_(std::move(path)) {
  fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd_ < 0) fail("cannot open", path_);
  struct stat st {};
  if (::fstat(fd_, &st) != 0) fail("cannot stat", path_);
  size_ = static_cast<std::uintmax_t>(st.st_size);
}

AppendFile::~AppendFile() {
  if (fd_ >= 0) ::close(fd_);
}

void AppendFile::append(std::string_view text) {
  buffer_.append(text);
  if (buffer_.size() >= (1u << 20)) write_out();
}

void AppendFile::write_out() {
  if (!write_all(fd_, buffer_.data(), buffer_.size())) fail("cannot write", path_);
  size_ += buffer_.size();
  buffer_.clear();
}

std::uintmax_t AppendFile::sync() {
  write_out();
  if (::fsync(fd_) != 0) fail("cannot flush", path_);
  return size_;
}

void AppendFile::finish(const std::filesystem::path& final_path) {
  sync();
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) fail("cannot close", path_);
  if (::rename(path_.c_str(), final_path.c_str()) != 0) fail("cannot rename into", final_path);
}

}  // namespace ratchet::io
