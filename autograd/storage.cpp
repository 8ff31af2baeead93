#include "autograd/storage.h"

#include <malloc.h>
#include <sys/mman.h>

#include <algorithm>
#include <cstdlib>
#include <mutex>
#include <new>
#include <string>
#include <unordered_map>
#include <vector>

namespace ag::pool {
namespace {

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

// Buffers of 8 MiB and more are 2 MiB aligned, sized in whole 2 MiB pages and marked for
// transparent huge pages (MADV_HUGEPAGE; the kernel here gives them only on request): a first
// touch then faults one page per 2 MiB instead of 512, and the activations' TLB misses fall.
// Rounding those sizes up wastes at most a fifth. MESHRET_HUGE_PAGES=0 in the environment turns
// this off (for measuring what it gives, or where huge pages are unwelcome).
constexpr size_t kHugePage = size_t(2) << 20;
constexpr size_t kHugeFrom = 4 * kHugePage;

bool huge(size_t size) {
  static const bool on = [] {
    const char* v = std::getenv("MESHRET_HUGE_PAGES");
    return !(v && std::string(v) == "0");
  }();
  return on && size >= kHugeFrom;
}

size_t rounded(size_t bytes) {
  const size_t unit = huge(bytes) ? kHugePage : kAlignment;
  return (bytes + unit - 1) / unit * unit;
}

void* allocate(size_t size) {
  void* p = std::aligned_alloc(huge(size) ? kHugePage : kAlignment, size);
  if (!p) throw std::bad_alloc();
  if (huge(size)) madvise(p, size, MADV_HUGEPAGE);  // advice only: without THP it is a no-op
  return p;
}

void note_acquired(Stats& s, size_t size) {
  s.live_bytes += size;
  s.peak_live_bytes = std::max(s.peak_live_bytes, s.live_bytes);
  s.peak_held_bytes = std::max(s.peak_held_bytes, s.live_bytes + s.cached_bytes);
}

}  // namespace

// The cache's bound: the pool holds (live + cached) at most twice the most the program has had
// live at once, and at least 64 MiB. Free lists are per exact size, so a loop whose shapes
// repeat needs a buffer of each size it uses, which can add up to more than its peak of live
// bytes (a buffer released before another size is asked for still has to stay); twice the peak
// has room for that, and such a loop (a training step) then finds every buffer cached and never
// faults pages in anew. When the shapes change (evaluation over clips of other lengths), buffers
// of sizes no longer asked for are given back to make room. (A fixed 4 GiB cap made each 6 GB
// `small` training step of 16 windows return and re-fault 2 GB: a quarter of its time in the
// kernel.)
constexpr size_t kMinBound = size_t(64) << 20;
size_t held_bound(const Stats& s, size_t size) {
  return std::max({2 * s.peak_live_bytes, 2 * (s.live_bytes + size), kMinBound});
}

void* acquire(size_t bytes) {
  if (bytes == 0) return nullptr;
  const size_t size = rounded(bytes);
  Pool& pool = the_pool();
  std::vector<void*> evicted;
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
    const size_t bound = held_bound(pool.stats, size);
    for (auto list = pool.free_lists.begin();
         list != pool.free_lists.end() && pool.stats.live_bytes + pool.stats.cached_bytes + size > bound; ++list)
      while (!list->second.empty() && pool.stats.live_bytes + pool.stats.cached_bytes + size > bound) {
        evicted.push_back(list->second.back());
        list->second.pop_back();
        pool.stats.cached_bytes -= list->first;
      }
    note_acquired(pool.stats, size);
  }
  for (void* p : evicted) std::free(p);
  return allocate(size);
}

void release(void* ptr, size_t bytes) {
  if (!ptr) return;
  const size_t size = rounded(bytes);
  Pool& pool = the_pool();
  std::lock_guard lock(pool.mutex);
  pool.stats.live_bytes -= size;
  pool.free_lists[size].push_back(ptr);
  pool.stats.cached_bytes += size;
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
