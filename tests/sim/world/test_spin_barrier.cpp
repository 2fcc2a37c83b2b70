// The barrier of the step's parallel region (sim/src/world/spin_barrier.h).
#include <catch2/catch.hpp>
#include <chrono>
#include <cstdint>
#include <thread>
#include <vector>

#include "world/line_vector.h"
#include "world/spin_barrier.h"

using ratchet::detail::SpinBarrier;

namespace {

// `team` threads, `rounds` rounds: each thread writes its slot, waits, reads every slot, waits. A
// barrier that let a thread through early would let it read a slot of the round before (or, after
// the second wait, write the next round's value while another still reads). Returns the number
// of stale reads seen.
long stale_reads(int team, int rounds) {
  SpinBarrier barrier;
  std::vector<long> slot(static_cast<std::size_t>(team) * 16, -1);  // a cache line apart
  std::vector<long> stale(static_cast<std::size_t>(team) * 16, 0);
  std::vector<std::thread> threads;
  for (int t = 0; t < team; ++t)
    threads.emplace_back([&, t] {
      barrier.set_team(team);
      int sense = 0;
      for (int r = 0; r < rounds; ++r) {
        slot[static_cast<std::size_t>(t) * 16] = r;
        barrier.wait(sense);
        for (int u = 0; u < team; ++u)
          stale[static_cast<std::size_t>(t) * 16] += slot[static_cast<std::size_t>(u) * 16] != r;
        barrier.wait(sense);
      }
    });
  for (std::thread& th : threads) th.join();
  long sum = 0;
  for (int t = 0; t < team; ++t) sum += stale[static_cast<std::size_t>(t) * 16];
  return sum;
}

}  // namespace

TEST_CASE("spin barrier: no thread passes before the team has arrived, and each sees the others' writes",
          "[world][threads]") {
  CHECK(stale_reads(2, 20000) == 0);
  CHECK(stale_reads(3, 2000) == 0);
  CHECK(stale_reads(4, 200) == 0);  // more threads than this machine's cores: the yielding wait
  CHECK(stale_reads(1, 10) == 0);   // a team of one never waits
}

TEST_CASE("spin barrier: a long wait (past the spins and yields, asleep) still ends at the arrival",
          "[world][threads]") {
  // World::advance's caller may run for milliseconds between steps while the others wait: they
  // spin, then yield, then sleep 50 us at a time; the wait must still end when the team is in.
  ratchet::detail::SpinBarrier barrier;
  long seen = 0;
  long written = 0;
  // Taken before the late thread exists, so that the wait measured cannot be shorter than its 40 ms
  // sleep, however the threads are scheduled.
  const auto t0 = std::chrono::steady_clock::now();
  std::thread late([&] {
    barrier.set_team(2);
    int sense = 0;
    std::this_thread::sleep_for(std::chrono::milliseconds(40));  // well past 16 384 spins + 2 048 yields
    written = 7;
    barrier.wait(sense);
  });
  barrier.set_team(2);
  int sense = 0;
  barrier.wait(sense);
  seen = written;
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  late.join();
  CHECK(seen == 7);
  CHECK(waited > 0.030);
}

TEST_CASE("line vectors: the per-grain arrays start on a cache line", "[world][threads]") {
  // The force loops' blocks are whole lines of grains only if every array starts on one.
  for (std::size_t n : {1u, 3u, 17u, 400u, 4096u}) {
    ratchet::detail::LineVector<double> d(n);
    ratchet::detail::LineVector<std::uint8_t> b(n);
    CHECK(reinterpret_cast<std::uintptr_t>(d.data()) % 64 == 0);
    CHECK(reinterpret_cast<std::uintptr_t>(b.data()) % 64 == 0);
    d.resize(3 * n + 5);  // and after a reallocation
    CHECK(reinterpret_cast<std::uintptr_t>(d.data()) % 64 == 0);
  }
}
