#include "nn/checkpoint.h"

#include <signal.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "files/atomic_file.h"

namespace nn {
namespace {

constexpr char kMagic[8] = {'M', 'E', 'S', 'H', 'R', 'E', 'T', 'C'};

uint64_t fnv1a(const uint8_t* data, size_t n, uint64_t h = 0xcbf29ce484222325ull) {
  for (size_t i = 0; i < n; ++i) h = (h ^ data[i]) * 0x100000001b3ull;
  return h;
}

size_t dtype_size(DType d) { return d == DType::f32 ? 4 : 8; }

template <typename T>
DType dtype_of();
template <>
DType dtype_of<float>() {
  return DType::f32;
}
template <>
DType dtype_of<double>() {
  return DType::f64;
}

template <typename T>
StoredTensor store(const std::string& name, const Tensor<T>& t) {
  StoredTensor s{name, dtype_of<T>(), t.shape(), std::vector<uint8_t>(t.numel() * sizeof(T))};
  std::memcpy(s.bytes.data(), t.data(), s.bytes.size());
  return s;
}

struct Writer {
  std::vector<uint8_t> out;
  template <typename V>
  void pod(V v) {
    const auto* p = reinterpret_cast<const uint8_t*>(&v);
    out.insert(out.end(), p, p + sizeof(V));
  }
  void bytes(const void* p, size_t n) { out.insert(out.end(), (const uint8_t*)p, (const uint8_t*)p + n); }
  void str(const std::string& s) {
    pod(uint32_t(s.size()));
    bytes(s.data(), s.size());
  }
};

// Reads with bounds checks; `what` names the place for the message on truncation.
struct Reader {
  const std::vector<uint8_t>& in;
  const std::string& path;
  size_t at = 0;
  void need(size_t n, const std::string& what) const {
    AG_CHECK(n <= in.size() - at, "checkpoint ", path, ": truncated in ", what, " (needs ", n, " bytes at offset ", at,
             ", the file has ", in.size(), ")");
  }
  template <typename V>
  V pod(const std::string& what) {
    need(sizeof(V), what);
    V v;
    std::memcpy(&v, in.data() + at, sizeof(V));
    at += sizeof(V);
    return v;
  }
  std::string str(const std::string& what) {
    const uint32_t n = pod<uint32_t>(what);
    need(n, what);
    std::string s(in.begin() + at, in.begin() + at + n);
    at += n;
    return s;
  }
};

}  // namespace

const char* dtype_name(DType d) {
  switch (d) {
    case DType::f32:
      return "float32";
    case DType::f64:
      return "float64";
    case DType::i64:
      return "int64";
  }
  return "unknown";
}

void Checkpoint::add(StoredTensor t) {
  AG_CHECK(!has(t.name), "checkpoint: tensor '", t.name, "' is stored twice");
  index_[t.name] = tensors_.size();
  tensors_.push_back(std::move(t));
}

void Checkpoint::put(const std::string& name, const Tensor<float>& t) { add(store(name, t)); }
void Checkpoint::put(const std::string& name, const Tensor<double>& t) { add(store(name, t)); }

void Checkpoint::put_int64(const std::string& name, const std::vector<int64_t>& values) {
  StoredTensor s{name, DType::i64, ag::Shape{int64_t(values.size())}, std::vector<uint8_t>(values.size() * 8)};
  std::memcpy(s.bytes.data(), values.data(), s.bytes.size());
  add(std::move(s));
}

const StoredTensor& Checkpoint::get(const std::string& name) const {
  auto it = index_.find(name);
  AG_CHECK(it != index_.end(), "checkpoint ", source, ": no tensor named '", name, "'");
  return tensors_[it->second];
}

template <typename T>
Tensor<T> Checkpoint::tensor(const std::string& name, const ag::Shape* expected) const {
  const StoredTensor& s = get(name);
  AG_CHECK(s.dtype == dtype_of<T>(), "checkpoint ", source, ": tensor '", name, "' is ", dtype_name(s.dtype),
           ", expected ", dtype_name(dtype_of<T>()));
  AG_CHECK(!expected || s.shape == *expected, "checkpoint ", source, ": tensor '", name, "' has shape ", s.shape,
           " but ", *expected, " is expected");
  Tensor<T> t = Tensor<T>::empty(s.shape);
  std::memcpy(t.data(), s.bytes.data(), s.bytes.size());
  return t;
}

std::vector<int64_t> Checkpoint::int64_values(const std::string& name) const {
  const StoredTensor& s = get(name);
  AG_CHECK(s.dtype == DType::i64, "checkpoint ", source, ": tensor '", name, "' is ", dtype_name(s.dtype),
           ", expected int64");
  std::vector<int64_t> v(s.shape.numel());
  std::memcpy(v.data(), s.bytes.data(), s.bytes.size());
  return v;
}

void save_checkpoint(const std::string& path, const Checkpoint& ckpt) {
  Writer w;
  w.bytes(kMagic, 8);
  w.pod(kCheckpointVersion);
  w.pod(uint32_t(ckpt.metadata.size()));
  for (auto& [k, v] : ckpt.metadata) w.str(k), w.str(v);
  w.pod(uint64_t(ckpt.tensors().size()));
  for (const StoredTensor& t : ckpt.tensors()) {
    w.str(t.name);
    w.pod(uint8_t(t.dtype));
    w.pod(uint8_t(t.shape.rank()));
    for (int i = 0; i < t.shape.rank(); ++i) w.pod(int64_t(t.shape[i]));
    w.pod(uint64_t(t.bytes.size()));
    w.pod(fnv1a(t.bytes.data(), t.bytes.size()));
    w.bytes(t.bytes.data(), t.bytes.size());
  }
  w.pod(fnv1a(w.out.data(), w.out.size()));

  const std::string error = files::write_file_atomically(path, std::string_view(reinterpret_cast<const char*>(w.out.data()), w.out.size()));
  if (!error.empty()) ag::fail("checkpoint ", error, "; the previous file, if any, is unchanged");
}

std::vector<std::string> remove_stale_checkpoint_temps(const std::string& path) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  const std::string prefix = target.filename().string() + ".tmp.";
  std::vector<std::string> removed;
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string digits = name.substr(prefix.size());
    if (digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos) continue;
    const pid_t pid = static_cast<pid_t>(std::stol(digits));
    // kill(pid, 0) probes without a signal: ESRCH means no such process (EPERM: one of another user).
    const bool running = pid != ::getpid() && (::kill(pid, 0) == 0 || errno != ESRCH);
    if (!running && fs::remove(e.path(), ec)) removed.push_back(e.path().string());
  }
  return removed;
}

Checkpoint load_checkpoint(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  AG_CHECK(file, "checkpoint ", path, ": cannot open the file");
  const std::vector<uint8_t> in((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  return read_checkpoint_bytes(in, path);
}

Checkpoint read_checkpoint_bytes(const std::vector<uint8_t>& in, const std::string& path) {
  Reader r{in, path};
  r.need(8, "the header");
  AG_CHECK(std::memcmp(in.data(), kMagic, 8) == 0, "checkpoint ", path,
           ": not a meshret checkpoint (bad magic number)");
  r.at = 8;
  const uint32_t version = r.pod<uint32_t>("the header");
  AG_CHECK(version <= kCheckpointVersion, "checkpoint ", path, ": format version ", version,
           " is newer than this build reads (", kCheckpointVersion, "); update meshret to load it");
  AG_CHECK(version >= 1, "checkpoint ", path, ": format version ", version, " is not valid");
  Checkpoint ckpt;
  ckpt.source = path;
  const uint32_t n_meta = r.pod<uint32_t>("the metadata");
  for (uint32_t i = 0; i < n_meta; ++i) {
    std::string key = r.str("the metadata");
    ckpt.metadata[key] = r.str("metadata '" + key + "'");
  }
  const uint64_t n_tensors = r.pod<uint64_t>("the tensor count");
  for (uint64_t i = 0; i < n_tensors; ++i) {
    StoredTensor t;
    t.name = r.str("the name of tensor " + std::to_string(i));
    const std::string what = "tensor '" + t.name + "'";
    const uint8_t dtype = r.pod<uint8_t>(what);
    AG_CHECK(dtype <= 2, "checkpoint ", path, ": ", what, " has an unknown dtype code ", int(dtype));
    t.dtype = DType(dtype);
    const uint8_t rank = r.pod<uint8_t>(what);
    AG_CHECK(rank <= ag::kMaxRank, "checkpoint ", path, ": ", what, " has rank ", int(rank));
    std::vector<int64_t> dims(rank);
    for (int64_t& d : dims) {
      d = r.pod<int64_t>(what);
      AG_CHECK(d >= 0 && d < (int64_t(1) << 40), "checkpoint ", path, ": ", what, " has a bad dimension ", d);
    }
    // Shape::numel multiplies the dimensions out in order, so their product must not overflow
    // int64 even where a later zero makes it empty ([2^39, 2^39, 0]); below 2^60 elements the
    // byte count (8 bytes each at most) cannot wrap around either. A plausible count that the file
    // does not hold is reported as truncation below.
    uint64_t count = 1;
    for (const int64_t d : dims)
      if (d > 0) {
        AG_CHECK(count <= (uint64_t(1) << 60) / uint64_t(d), "checkpoint ", path, ": ", what, " has shape ",
                 ag::Shape(dims), ", whose element count overflows (corrupt file)");
        count *= uint64_t(d);
      }
    t.shape = ag::Shape(dims);
    const uint64_t nbytes = r.pod<uint64_t>(what);
    AG_CHECK(nbytes == uint64_t(t.shape.numel()) * dtype_size(t.dtype), "checkpoint ", path, ": ", what, " holds ",
             nbytes, " bytes, but shape ", t.shape, " of ", dtype_name(t.dtype), " needs ",
             uint64_t(t.shape.numel()) * dtype_size(t.dtype));
    const uint64_t checksum = r.pod<uint64_t>(what);
    r.need(nbytes, what);
    t.bytes.assign(in.begin() + r.at, in.begin() + r.at + nbytes);
    r.at += nbytes;
    AG_CHECK(fnv1a(t.bytes.data(), t.bytes.size()) == checksum, "checkpoint ", path, ": ", what,
             " is corrupted (its checksum does not match)");
    AG_CHECK(!ckpt.has(t.name), "checkpoint ", path, ": ", what, " is stored twice");
    ckpt.add(std::move(t));
  }
  const size_t body = r.at;
  const uint64_t file_checksum = r.pod<uint64_t>("the final checksum");
  AG_CHECK(fnv1a(in.data(), body) == file_checksum, "checkpoint ", path,
           ": the header or metadata is corrupted (the file checksum does not match)");
  AG_CHECK(r.at == in.size(), "checkpoint ", path, ": ", in.size() - r.at, " unexpected bytes after the end");
  return ckpt;
}

template <typename T>
void save_module(Checkpoint& ckpt, Module<T>& module, const std::string& prefix) {
  module.visit_parameters([&](const std::string& name, Tensor<T>& p) { ckpt.put(prefix + name, p); });
}

template <typename T>
void load_module(const Checkpoint& ckpt, Module<T>& module, const std::string& prefix) {
  auto params = module.named_parameters();
  std::vector<Tensor<T>> values;
  for (auto& [name, p] : params) values.push_back(ckpt.tensor<T>(prefix + name, p->shape()));
  for (const StoredTensor& t : ckpt.tensors()) {
    if (t.name.compare(0, prefix.size(), prefix) != 0) continue;
    bool known = false;
    for (auto& [name, p] : params) known = known || prefix + name == t.name;
    AG_CHECK(known, "checkpoint ", ckpt.source, ": holds '", t.name,
             "', which the model does not have (a checkpoint of another architecture or preset?)");
  }
  ag::NoGradGuard no_grad;
  for (size_t i = 0; i < params.size(); ++i)
    std::memcpy(params[i].second->data(), values[i].data(), values[i].numel() * sizeof(T));
}

template Tensor<float> Checkpoint::tensor<float>(const std::string&, const ag::Shape*) const;
template Tensor<double> Checkpoint::tensor<double>(const std::string&, const ag::Shape*) const;
template void save_module(Checkpoint&, Module<float>&, const std::string&);
template void save_module(Checkpoint&, Module<double>&, const std::string&);
template void load_module(const Checkpoint&, Module<float>&, const std::string&);
template void load_module(const Checkpoint&, Module<double>&, const std::string&);

}  // namespace nn
