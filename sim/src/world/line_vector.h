// Arrays that start on a cache line: the per-grain arrays the force loops' threads write, each its
// own block of grains. With blocks of whole lines (World::Impl::kGrainLine grains) no line holds
// two threads' grains, so no line passes between the cores while both write (false sharing). With
// malloc's 16-byte alignment every such array had a line across each block boundary.
//
// And a page of nothing on either side of each array. A core's prefetchers run a stream on past
// the last line a loop reads, to the end of its 4 KiB page but not into the next: with arrays back
// to back, the thread at the end of one array took the first lines of the next, the other
// thread's, into its cache at every pass, and the owner's next write to each waited for the line
// to come back. Inside an array the threads walk their blocks away from each other
// (World::Impl::walks_down). Out of tree, a clock per thread, the vCPUs 214–247 ns apart: the
// second thread's predictor took 3.3–4.5 µs and its corrector 6.0–6.2 µs for its 200 grains of the
// paper's sample before both changes, 1.3–1.6 and 1.0–1.5 µs after.
#pragma once

#include <cstddef>
#include <limits>
#include <new>
#include <vector>

namespace ratchet::detail {

template <class T>
struct LineAllocator {
  using value_type = T;
  static constexpr std::align_val_t kLine{64};
  static constexpr std::size_t kGuard = 4096;  ///< bytes of nothing before and after the array
  LineAllocator() = default;
  template <class U>
  LineAllocator(const LineAllocator<U>&) noexcept {}
  T* allocate(std::size_t count) {
    if (count > (std::numeric_limits<std::size_t>::max() - 2 * kGuard) / sizeof(T))
      throw std::bad_array_new_length();
    auto* base = static_cast<unsigned char*>(::operator new(count * sizeof(T) + 2 * kGuard, kLine));
    return reinterpret_cast<T*>(base + kGuard);
  }
  void deallocate(T* p, std::size_t) noexcept {
    ::operator delete(reinterpret_cast<unsigned char*>(p) - kGuard, kLine);
  }
  friend bool operator==(const LineAllocator&, const LineAllocator&) { return true; }
};

template <class T>
using LineVector = std::vector<T, LineAllocator<T>>;

}  // namespace ratchet::detail
