// The barrier of the force loops' threads: a sense-reversing counter on which the threads that
// arrived first spin. For the two threads of this machine an OpenMP barrier took 0.7-0.8 us (out of
// tree, 20 000 in a row), this one 0.09 us, about a cache line there and back; a step has two, and
// World::advance's team two more. A waiting thread first spins on the flag alone, 65 536 times
// (tens of microseconds, more than a phase's imbalance), without PAUSE: a hypervisor watches for
// loops of PAUSE (pause-loop exiting, taken for a vCPU waiting on a lock that a descheduled vCPU
// holds) and after a few thousand cycles of one exits the VM, and the vCPU may come back well
// after the release. Out of tree, two threads on this VM: 2-5 us a step less (medians of 12
// alternating runs) with the bare spins first. Then it spins with PAUSE 16 384 times (0.5 ms
// here: another thread descheduled), then yields its core on each further spin, and after 2 048
// yields sleeps 50 us a spin (World::advance's caller may run for milliseconds between two steps).
// A team larger than the CPUs the process may run on yields at once: a spinning thread would hold
// the core its partner needs.
#pragma once

#include <atomic>
#include <chrono>
#include <thread>

#include "ratchet/sim/world/world.h"

namespace ratchet::detail {

class SpinBarrier {
 public:
  /// The team: every thread of the region calls this with the same count before its first wait()
  /// (the region may have fewer threads than were asked for).
  void set_team(int team) {
    team_.store(team, std::memory_order_relaxed);
    spin_limit_.store(team > World::usable_cpus() ? 0 : kSpins, std::memory_order_relaxed);
  }

  /// Waits for the team. `sense` is the calling thread's own, 0 at the start of the region. What a
  /// thread wrote before its call is seen by every thread after theirs.
  void wait(int& sense) {
    const int team = team_.load(std::memory_order_relaxed);
    if (team <= 1) return;
    const long spin_limit = spin_limit_.load(std::memory_order_relaxed);
    sense ^= 1;
    if (arrived_.fetch_add(1, std::memory_order_acq_rel) == team - 1) {
      arrived_.store(0, std::memory_order_relaxed);  // before the release: seen by the next wait
      released_.store(sense, std::memory_order_release);
      return;
    }
    const long bare_limit = spin_limit > 0 ? kBareSpins : 0;
    for (long spins = 0; released_.load(std::memory_order_acquire) != sense; ++spins) {
      if (spins < bare_limit) continue;  // no PAUSE (see the top)
      if (spins < bare_limit + spin_limit)
        pause();
      else if (spins < bare_limit + spin_limit + kYields)
        std::this_thread::yield();
      else  // a long wait (World::advance's caller writing a frame, say): off the core
        std::this_thread::sleep_for(std::chrono::microseconds(50));
    }
  }

 private:
  static constexpr long kBareSpins = 1L << 16;
  static constexpr long kSpins = 1L << 14;
  static constexpr long kYields = 1L << 11;
  static void pause() {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
  }
  std::atomic<int> team_{1};
  std::atomic<long> spin_limit_{kSpins};
  alignas(64) std::atomic<int> arrived_{0};
  alignas(64) std::atomic<int> released_{0};
};

}  // namespace ratchet::detail
