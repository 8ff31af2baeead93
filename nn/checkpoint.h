#pragma once
// Checkpoints: named tensors and text metadata in the project's own versioned binary format,
// written atomically (a temporary file in the same folder, flushed, then renamed over the target).
//
// File layout (little-endian), version 1:
//   "MESHRETC" magic (8 bytes), u32 version
//   u32 metadata count, then per entry: u32 length + key bytes, u32 length + value bytes
//   u64 tensor count, then per tensor: u32 length + name, u8 dtype (0 f32, 1 f64, 2 i64),
//     u8 rank, i64 dims[rank], u64 byte count, u64 FNV-1a of the data, the data
//   u64 FNV-1a of every byte before it
// The per-tensor checksum lets a corrupted file be reported by the first tensor that is damaged.

#include <map>
#include <string>
#include <vector>

#include "nn/module.h"

namespace nn {

enum class DType : uint8_t { f32 = 0, f64 = 1, i64 = 2 };
const char* dtype_name(DType d);

struct StoredTensor {
  std::string name;
  DType dtype;
  ag::Shape shape;
  std::vector<uint8_t> bytes;
};

class Checkpoint {
 public:
  std::map<std::string, std::string> metadata;
  std::string source = "(in memory)";  // the file it was loaded from, for messages

  void put(const std::string& name, const Tensor<float>& t);
  void put(const std::string& name, const Tensor<double>& t);
  void put_int64(const std::string& name, const std::vector<int64_t>& values);
  bool has(const std::string& name) const { return index_.count(name) > 0; }
  const StoredTensor& get(const std::string& name) const;  // fails naming the tensor when absent
  const std::vector<StoredTensor>& tensors() const { return tensors_; }

  // The tensor as T, checking its dtype and, when `expected` is given, its shape.
  template <typename T>
  Tensor<T> tensor(const std::string& name, const ag::Shape* expected = nullptr) const;
  template <typename T>
  Tensor<T> tensor(const std::string& name, const ag::Shape& expected) const {
    return tensor<T>(name, &expected);
  }
  std::vector<int64_t> int64_values(const std::string& name) const;

  void add(StoredTensor t);  // fails on a duplicate name

 private:
  std::vector<StoredTensor> tensors_;
  std::map<std::string, size_t> index_;
};

inline constexpr uint32_t kCheckpointVersion = 1;

// Writes atomically (through PATH.tmp.PID in the same folder); on failure the target is untouched
// and the temporary file removed.
void save_checkpoint(const std::string& path, const Checkpoint& ckpt);
// Removes the temporary files PATH.tmp.PID that writes of `path` killed before their rename (a
// SIGKILL, a power cut) left behind: those of processes no longer running, and this process's
// own (so call it while this process is not writing `path`, as the trainer does at its start).
// A running process's file is kept: it may be writing it now. Returns the files removed.
std::vector<std::string> remove_stale_checkpoint_temps(const std::string& path);
// Reads and validates the whole file (magic, version, sizes, every checksum) before returning.
Checkpoint load_checkpoint(const std::string& path);
// The same from the file's bytes in memory; `path` names the file in messages.
Checkpoint read_checkpoint_bytes(const std::vector<uint8_t>& bytes, const std::string& path);

// Every parameter of `module` as "<prefix><name>".
template <typename T>
void save_module(Checkpoint& ckpt, Module<T>& module, const std::string& prefix = "model.");
// Loads every parameter of `module` from "<prefix><name>": all are checked (present, dtype,
// shape) before any is written, so a mismatch leaves the module as it was.
template <typename T>
void load_module(const Checkpoint& ckpt, Module<T>& module, const std::string& prefix = "model.");

}  // namespace nn
