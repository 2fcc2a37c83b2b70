// The barrier inside the step's parallel region: a sense-reversing counter on which the threads
// that arrived first spin. For the two threads of this machine an OpenMP barrier took 0.7-0.8 us
// (out of tree, 20 000 in a row), this one 0.09 us, about a cache line there and back; a step has
// two. A thread still waiting after 16 384 spins (0.1-0.5 ms: another thread descheduled on a machine
// with more threads than cores) yields its core on each further spin.
#pragma once

#include <atomic>
#include <thread>

namespace ratchet::detail {

class SpinBarrier {
 public:
  /// The team: every thread of the region calls this with the same count before its first wait()
  /// (the region may have fewer threads than were asked for).
  void set_team(int team) { team_.store(team, std::memory_order_relaxed); }

  /// Waits for the team. `sense` is the calling thread's own, 0 at the start of the region. What a
  /// thread wrote before its call is seen by every thread after theirs.
  void wait(int& sense) {
    const int team = team_.load(std::memory_order_relaxed);
    if (team <= 1) return;
    sense ^= 1;
    if (arrived_.fetch_add(1, std::memory_order_acq_rel) == team - 1) {
      arrived_.store(0, std::memory_order_relaxed);  // before the release: seen by the next wait
      released_.store(sense, std::memory_order_release);
      return;
    }
    for (long spins = 0; released_.load(std::memory_order_acquire) != sense; ++spins) {
      if (spins < kSpins)
        pause();
      else
        std::this_thread::yield();
    }
  }

 private:
  static constexpr long kSpins = 1L << 14;
  static void pause() {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
  }
  std::atomic<int> team_{1};
  alignas(64) std::atomic<int> arrived_{0};
  alignas(64) std::atomic<int> released_{0};
};

}  // namespace ratchet::detail
