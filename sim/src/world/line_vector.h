// Arrays that start on a cache line: the per-grain arrays the force loops' threads write, each its
// own block of grains. With blocks of whole lines (World::Impl::kGrainLine grains) no line holds
// two threads' grains, so no line passes between the cores while both write (false sharing). With
// malloc's 16-byte alignment every such array had a line across each block boundary.
#pragma once

#include <cstddef>
#include <new>
#include <vector>

namespace ratchet::detail {

template <class T>
struct LineAllocator {
  using value_type = T;
  static constexpr std::align_val_t kLine{64};
  LineAllocator() = default;
  template <class U>
  LineAllocator(const LineAllocator<U>&) noexcept {}
  T* allocate(std::size_t count) { return static_cast<T*>(::operator new(count * sizeof(T), kLine)); }
  void deallocate(T* p, std::size_t) noexcept { ::operator delete(p, kLine); }
  friend bool operator==(const LineAllocator&, const LineAllocator&) { return true; }
};

template <class T>
using LineVector = std::vector<T, LineAllocator<T>>;

}  // namespace ratchet::detail
