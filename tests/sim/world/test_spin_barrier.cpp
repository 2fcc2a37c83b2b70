// The barrier of the step's parallel region (sim/src/world/spin_barrier.h).
#include <catch2/catch.hpp>
#include <thread>
#include <vector>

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
