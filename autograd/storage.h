#pragma once
// Storage<T>: an owned, 64-byte aligned buffer of T drawn from a process-wide pool.
//
// Why a pool: a training step allocates the same activation buffers every step. glibc's malloc
// hands large blocks back to the kernel, and on these machines a freshly faulted-in page costs
// about 12 us per 4 KiB (docs/DESIGN.md section 3), so a step that allocates anew is bound by page
// faults. Released buffers are kept in per-size free lists and handed out again.

#include <cstddef>
#include <cstdint>
#include <utility>

namespace ag {

// The pool is shared by all scalar types; it deals in bytes.
namespace pool {
void* acquire(size_t bytes);            // uninitialised, 64-byte aligned; nullptr for 0 bytes
void release(void* ptr, size_t bytes);  // back to the free list (the pool's bound: storage.cpp)
struct Stats {
  size_t system_allocations = 0;  // buffers that had to come from the system
  size_t reuses = 0;              // buffers handed out again from a free list
  size_t cached_bytes = 0;        // bytes held in the free lists now
  size_t live_bytes = 0;          // bytes handed out and not yet released
  size_t peak_live_bytes = 0;     // the most live_bytes has been
  size_t peak_held_bytes = 0;     // the most live_bytes + cached_bytes has been
};
Stats stats();
void clear();  // returns every cached buffer to the system
}  // namespace pool

template <typename T>
class Storage {
 public:
  Storage() = default;
  explicit Storage(int64_t size) : data_(static_cast<T*>(pool::acquire(size_t(size) * sizeof(T)))), size_(size) {}
  Storage(Storage&& o) noexcept : data_(std::exchange(o.data_, nullptr)), size_(std::exchange(o.size_, 0)) {}
  Storage& operator=(Storage&& o) noexcept {
    if (this != &o) {
      reset();
      data_ = std::exchange(o.data_, nullptr);
      size_ = std::exchange(o.size_, 0);
    }
    return *this;
  }
  Storage(const Storage&) = delete;
  Storage& operator=(const Storage&) = delete;
  ~Storage() { reset(); }

  void reset() {
    if (data_) pool::release(data_, size_t(size_) * sizeof(T));
    data_ = nullptr;
    size_ = 0;
  }
  T* data() { return data_; }
  const T* data() const { return data_; }
  int64_t size() const { return size_; }
  bool empty() const { return data_ == nullptr; }

 private:
  T* data_ = nullptr;
  int64_t size_ = 0;
};

}  // namespace ag
