// Sequences: frames drawn and encoded off the caller's thread, numbered in push order; ffmpeg's
// absence is reported in one line.
#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <thread>

#include "ratchet/render/sequence.h"
#include "render/frames.h"

using namespace ratchet;
using namespace ratchet::render;
using namespace ratchet::testing;

namespace {
std::vector<char> slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}
Frame moving(int k) {
  Frame f = grains_frame({{0.0 + 0.1 * k, 0.0}, {1.2, 0.0}, {0.6, 1.0}});
  f.contacts.push_back(contact(0, 1, {0.6, 0}, {-1, 0}, 1.0 + k));
  f.step = k;
  f.hud.cycle = k;
  return f;
}
}  // namespace

TEST_CASE("sequence: writes frame_%06d.png in push order, off the caller's thread", "[render][sequence]") {
  for (int encoders : {0, 2}) {
    const ScratchDir tmp("seq_order" + std::to_string(encoders));
    const std::filesystem::path dir = tmp / "frames";
    SequenceOptions o;
    o.directory = dir, o.width = 320, o.height = 240, o.layers = Layers::all(), o.encoders = encoders,
    o.queue = 2;
    o.first_index = 5;
    Sequence seq(o);
    for (int k = 0; k < 6; ++k) seq.push(moving(k % 3));  // frames 0,1,2,0,1,2
    seq.finish();
    seq.finish();  // idempotent
    const SequenceStats st = seq.stats();
    CHECK(st.written == 6);
    CHECK(st.render_seconds > 0.0);
    CHECK(st.encode_seconds > 0.0);
    for (int k = 0; k < 6; ++k) REQUIRE(std::filesystem::exists(seq.path_of(5 + k)));
    CHECK(seq.path_of(7).filename() == "frame_000007.png");
    CHECK(!std::filesystem::exists(seq.path_of(4)));
    CHECK(!std::filesystem::exists(seq.path_of(11)));
    // The same frame gives the same file; different frames differ: the numbering follows push order.
    CHECK(slurp(seq.path_of(5)) == slurp(seq.path_of(8)));
    CHECK(slurp(seq.path_of(6)) == slurp(seq.path_of(9)));
    CHECK(slurp(seq.path_of(5)) != slurp(seq.path_of(6)));
    for (const auto& e : std::filesystem::directory_iterator(dir))
      CHECK(e.path().filename().string().find(".tmp.") == std::string::npos);
    CHECK_THROWS_AS(seq.push(moving(0)), std::logic_error);
  }
}

TEST_CASE("sequence: wait() returns once every frame pushed is on disk, and the sequence goes on",
          "[render][sequence]") {
  for (int encoders : {0, 1}) {
    const ScratchDir tmp("seq_wait" + std::to_string(encoders));
    SequenceOptions o;
    o.directory = tmp / "frames", o.width = 160, o.height = 120, o.encoders = encoders, o.first_index = 3;
    Sequence seq(o);
    seq.wait();  // nothing pushed: returns at once
    for (int k = 0; k < 3; ++k) seq.push(moving(k));
    seq.wait();
    CHECK(seq.stats().written == 3);
    for (int k = 3; k < 6; ++k) CHECK(std::filesystem::exists(seq.path_of(k)));
    seq.push(moving(0));
    seq.finish();
    CHECK(seq.stats().written == 4);
    CHECK(std::filesystem::exists(seq.path_of(6)));
  }
}

TEST_CASE("sequence: bad options are refused, and write errors reach the caller", "[render][sequence]") {
  // A directory that is a file: refused at once, in one line.
  const ScratchDir tmp("seq_errors");
  const std::filesystem::path dir = tmp / "blocked";
  { std::ofstream(dir) << "x"; }
  SequenceOptions o;
  o.directory = dir;
  CHECK_THROWS_AS(Sequence(o), RenderError);
  o.directory = tmp / "size";
  o.width = 9000;
  CHECK_THROWS_AS(Sequence(o), RenderError);
  // Write errors surface from finish(): the directory vanishes under the sequence.
  o.width = 64, o.height = 48;
  o.directory = tmp / "vanish";
  Sequence seq(o);
  std::filesystem::remove_all(o.directory);
  seq.push(moving(0));
  CHECK_THROWS_AS(seq.wait(), RenderError);  // wait() too
  CHECK_THROWS_AS(seq.finish(), RenderError);
}

TEST_CASE("assemble_mp4: without ffmpeg on PATH it says so in one line", "[render][sequence]") {
  const ScratchDir tmp("seq_nopath");
  const std::filesystem::path empty = tmp.path();
  const char* old = std::getenv("PATH");
  const std::string saved = old ? old : "";
  ::setenv("PATH", empty.c_str(), 1);
  CHECK(find_on_path("ffmpeg").empty());
  const Result<std::filesystem::path> r = assemble_mp4(empty, 25);
  ::setenv("PATH", saved.c_str(), 1);
  REQUIRE(!r.ok());
  CHECK(r.error().find("ffmpeg is not installed") != std::string::npos);
  CHECK(r.error().find('\n') == std::string::npos);
  CHECK(!find_on_path("sh").empty());  // and the lookup does find what is there
}
