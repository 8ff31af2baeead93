// libFuzzer target: the checkpoint reader, from bytes in memory. Bad files throw ag::Error (the
// reader's documented way to fail) naming the file; anything else escaping is a finding.
#include "nn/checkpoint.h"

#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::vector<uint8_t> bytes(data, data + size);
  try {
    const nn::Checkpoint c = nn::read_checkpoint_bytes(bytes, "fuzz.ckpt");
    for (const nn::StoredTensor& t : c.tensors()) {
      if (t.dtype == nn::DType::f32) (void)c.tensor<float>(t.name);
      if (t.dtype == nn::DType::f64) (void)c.tensor<double>(t.name);
      if (t.dtype == nn::DType::i64) (void)c.int64_values(t.name);
    }
  } catch (const ag::Error& e) {
    if (std::string(e.what()).find("fuzz.ckpt") == std::string::npos) std::abort();  // must name the file
  }
  return 0;
}
