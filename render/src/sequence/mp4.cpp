// assemble_mp4: a PNG sequence → H.264 with ffmpeg, run directly (posix_spawn, no shell).
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

#include "ratchet/render/sequence.h"

extern char** environ;

namespace ratchet::render {

std::filesystem::path find_on_path(const std::string& program) {
  const char* path = std::getenv("PATH");
  if (!path) return {};
  std::string dirs(path);
  std::size_t start = 0;
  while (start <= dirs.size()) {
    const std::size_t end = std::min(dirs.find(':', start), dirs.size());
    const std::string dir = dirs.substr(start, end - start);
    start = end + 1;
    if (dir.empty()) continue;
    const std::filesystem::path p = std::filesystem::path(dir) / program;
    std::error_code ec;
    if (std::filesystem::is_regular_file(p, ec) && ::access(p.c_str(), X_OK) == 0) return p;
  }
  return {};
}

Result<std::filesystem::path> assemble_mp4(const std::filesystem::path& frames, double fps,
                                           std::optional<std::filesystem::path> output) {
  using R = Result<std::filesystem::path>;
  const std::filesystem::path directory =
      frames.filename().empty() ? frames.parent_path() : frames;  // "run/frames/"
  if (!(fps > 0.0)) return R::failure("assemble_mp4: fps must be > 0");
  const std::filesystem::path ffmpeg = find_on_path("ffmpeg");
  if (ffmpeg.empty())
    return R::failure("ffmpeg is not installed (not found on PATH): the frames are in " + directory.string() +
                      "; install it (apt-get install ffmpeg) to assemble a video");
  // The first frame's number (a resumed sequence need not start at 0).
  const std::regex name(R"(frame_(\d{6})\.png)");
  int first = INT_MAX, count = 0;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(directory, ec)) {
    std::smatch m;
    const std::string f = e.path().filename().string();
    if (std::regex_match(f, m, name)) first = std::min(first, std::stoi(m[1])), ++count;
  }
  if (ec) return R::failure("assemble_mp4: cannot read " + directory.string() + ": " + ec.message());
  if (count == 0) return R::failure("assemble_mp4: no frame_NNNNNN.png in " + directory.string());
  const std::filesystem::path out =
      output ? *output : directory.parent_path() / (directory.filename().string() + ".mp4");
  std::filesystem::path tmp = out, log = out;
  tmp += ".tmp." + std::to_string(::getpid());
  log += ".ffmpeg.log";

  char rate[32];
  std::snprintf(rate, sizeof rate, "%g", fps);
  std::vector<std::string> args{ffmpeg.string(),
                                "-nostdin",
                                "-y",
                                "-loglevel",
                                "error",
                                "-framerate",
                                rate,
                                "-start_number",
                                std::to_string(first),
                                "-i",
                                (directory / "frame_%06d.png").string(),
                                "-c:v",
                                "libx264",
                                "-pix_fmt",
                                "yuv420p",
                                "-vf",
                                "pad=ceil(iw/2)*2:ceil(ih/2)*2",
                                "-f",
                                "mp4",
                                tmp.string()};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, ffmpeg.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) return R::failure("assemble_mp4: cannot start " + ffmpeg.string());
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::ifstream in(log);
    std::string line, last;
    while (std::getline(in, line))
      if (!line.empty()) last = line;
    std::filesystem::remove(tmp, ec);
    return R::failure(
        "ffmpeg failed (" +
        std::string(WIFEXITED(status) ? "exit " + std::to_string(WEXITSTATUS(status)) : "killed") + ")" +
        (last.empty() ? "" : ": " + last) + " (log: " + log.string() + ")");
  }
  std::filesystem::rename(tmp, out, ec);
  if (ec)
    return R::failure("assemble_mp4: cannot rename " + tmp.string() + " to " + out.string() + ": " +
                      ec.message());
  std::filesystem::remove(log, ec);
  return out;
}

}  // namespace ratchet::render
