#include "autograd/storage.h"

#include <malloc.h>

#include <algorithm>
#include <cstdlib>
#include <mutex>
#include <new>
#include <unordered_map>
#include <vector>

namespace ag::pool {
namespace {

// Past this many cached bytes, released buffers go back to the system.
constexpr size_t kMaxCachedBytes = size_t(4) << 30;
constexpr size_t kAlignment = 64;

struct Pool {
  std::mutex mutex;
  std::unordered_map<size_t, std::vector<void*>> free_lists;  // by rounded size in bytes
  Stats stats;
  ~Pool() {
    for (auto& [bytes, list] : free_lists)
      for (void* p : list) std::free(p);
  }
};

Pool& the_pool() {
  static Pool* pool = [] {
    // glibc serves blocks above 128 KiB by mmap and trims freed memory back to the kernel, so
    // the buffers that Eigen's GEMM mallocs and frees for packing on every product are faulted
    // in anew each time (about 12 us per 4 KiB here). Keep them in the heap instead.
    mallopt(M_MMAP_THRESHOLD, 512 << 20);
    mallopt(M_TRIM_THRESHOLD, 1 << 30);
    return new Pool;  // never destroyed: tensors may outlive static destruction order
  }();
  return *pool;
}

size_t rounded(size_t bytes) { return (bytes + kAlignment - 1) / kAlignment * kAlignment; }

void note_acquired(Stats& s, size_t size) {
  s.live_bytes += size;
  s.peak_live_bytes = std::max(s.peak_live_bytes, s.live_bytes);
  s.peak_held_bytes = std::max(s.peak_held_bytes, s.live_bytes + s.cached_bytes);
}

}  // namespace

void* acquire(size_t bytes) {
  if (bytes == 0) return nullptr;
  size_t size = rounded(bytes);
  Pool& pool = the_pool();
  {
    std::lock_guard lock(pool.mutex);
    auto it = pool.free_lists.find(size);
    if (it != pool.free_lists.end() && !it->second.empty()) {
      void* p = it->second.back();
      it->second.pop_back();
      pool.stats.cached_bytes -= size;
      ++pool.stats.reuses;
      note_acquired(pool.stats, size);
      return p;
    }
    ++pool.stats.system_allocations;
    note_acquired(pool.stats, size);
  }
  void* p = std::aligned_alloc(kAlignment, size);
  if (!p) throw std::bad_alloc();
  return p;
}

void release(void* ptr, size_t bytes) {
  if (!ptr) return;
  size_t size = rounded(bytes);
  Pool& pool = the_pool();
  {
    std::lock_guard lock(pool.mutex);
    pool.stats.live_bytes -= size;
    if (pool.stats.cached_bytes + size <= kMaxCachedBytes) {
      pool.free_lists[size].push_back(ptr);
      pool.stats.cached_bytes += size;
      return;
    }
  }
  std::free(ptr);
}

Stats stats() {
  Pool& pool = the_pool();
  std::lock_guard lock(pool.mutex);
  return pool.stats;
}

void clear() {
  Pool& pool = the_pool();
  std::lock_guard lock(pool.mutex);
  for (auto& [bytes, list] : pool.free_lists)
    for (void* p : list) std::free(p);
  pool.free_lists.clear();
  pool.stats.cached_bytes = 0;
}

}  // namespace ag::pool
