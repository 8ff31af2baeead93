// Checkpoints: bit-exact round trips, and rejection of truncated, corrupted and mismatched files.
#include <doctest/doctest.h>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "nn/checkpoint.h"
#include "nn/mlp.h"
#include "nn/optim.h"

using namespace nn;
namespace fs = std::filesystem;

namespace {

std::string temp_path(const std::string& name) { return std::string(MESHRET_TEST_TMP) + "/" + name; }

std::vector<uint8_t> read_bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}
void write_bytes(const std::string& path, const std::vector<uint8_t>& bytes) {
  std::ofstream f(path, std::ios::binary);
  f.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
}

// A trained-a-little model and its optimiser, so that the Adam moments are not zeros.
struct Trained {
  ag::Rng rng{3};
  MLP<float> mlp{{4, 8, 2}, Activation::tanh, rng};
  Adam<float> adam{mlp.named_parameters(), AdamOptions{.lr = 1e-2}};
  Trained() {
    for (int i = 0; i < 3; ++i) {
      ag::sum(mlp.forward(Tensor<float>::randn({5, 4}, rng))).backward();
      adam.step();
      adam.zero_grad();
    }
  }
  Checkpoint save() {
    Checkpoint c;
    c.metadata["preset"] = "test";
    save_module(c, mlp);
    adam.save_state(c);
    return c;
  }
};

}  // namespace

TEST_CASE("a checkpoint round trip restores bit-identical parameters and optimiser state") {
  Trained a;
  const std::string path = temp_path("roundtrip.ckpt");
  save_checkpoint(path, a.save());
  Checkpoint loaded = load_checkpoint(path);
  CHECK(loaded.metadata.at("preset") == "test");
  ag::Rng other(99);
  MLP<float> mlp({4, 8, 2}, Activation::tanh, other);
  Adam<float> adam(mlp.named_parameters(), AdamOptions{.lr = 1e-2});
  load_module(loaded, mlp);
  adam.load_state(loaded);
  for (auto& [name, p] : a.mlp.named_parameters()) CHECK(mlp.parameter(name).to_vector() == p->to_vector());
  // Same state: one more identical step gives identical parameters.
  ag::Rng r1(5), r2(5);
  ag::sum(a.mlp.forward(Tensor<float>::randn({5, 4}, r1))).backward();
  ag::sum(mlp.forward(Tensor<float>::randn({5, 4}, r2))).backward();
  a.adam.step();
  adam.step();
  for (auto& [name, p] : a.mlp.named_parameters()) CHECK(mlp.parameter(name).to_vector() == p->to_vector());
  // No temporary file is left beside the checkpoint.
  for (auto& entry : fs::directory_iterator(MESHRET_TEST_TMP))
    CHECK(entry.path().filename().string().find("roundtrip.ckpt.tmp") == std::string::npos);
}

TEST_CASE("truncated and corrupted checkpoints are rejected with the offending place") {
  Trained a;
  const std::string path = temp_path("good.ckpt");
  save_checkpoint(path, a.save());
  const std::vector<uint8_t> good = read_bytes(path);

  const std::string bad = temp_path("bad.ckpt");
  write_bytes(bad, std::vector<uint8_t>(good.begin(), good.begin() + long(good.size() / 2)));
  CHECK_THROWS_WITH_AS(load_checkpoint(bad), doctest::Contains("bad.ckpt: truncated in tensor '"), ag::Error);
  write_bytes(bad, std::vector<uint8_t>(good.begin(), good.end() - 4));
  CHECK_THROWS_WITH_AS(load_checkpoint(bad), doctest::Contains("truncated in the final checksum"), ag::Error);
  write_bytes(bad, {});
  CHECK_THROWS_WITH_AS(load_checkpoint(bad), doctest::Contains("truncated in the header"), ag::Error);

  // Flip one byte of the last float of the first tensor's data ("model.0.weight", 8 x 4).
  std::vector<uint8_t> flipped = good;
  const std::string first = "model.0.weight";
  auto at = std::search(flipped.begin(), flipped.end(), first.begin(), first.end()) - flipped.begin();
  const size_t data_start = size_t(at) + first.size() + 1 + 1 + 2 * 8 + 8 + 8;
  flipped[data_start + 8 * 4 * 4 - 1] ^= 0x40;
  write_bytes(bad, flipped);
  CHECK_THROWS_WITH_AS(load_checkpoint(bad), doctest::Contains("tensor 'model.0.weight' is corrupted"), ag::Error);

  std::vector<uint8_t> header = good;
  header[14] ^= 0x01;  // inside the metadata
  write_bytes(bad, header);
  CHECK_THROWS_AS(load_checkpoint(bad), ag::Error);

  std::vector<uint8_t> magic = good;
  magic[0] = 'X';
  write_bytes(bad, magic);
  CHECK_THROWS_WITH_AS(load_checkpoint(bad), doctest::Contains("not a meshret checkpoint"), ag::Error);
  std::vector<uint8_t> version = good;
  version[8] = 7;
  write_bytes(bad, version);
  CHECK_THROWS_WITH_AS(load_checkpoint(bad), doctest::Contains("version 7 is newer than this build reads (1)"),
                       ag::Error);
  CHECK_THROWS_WITH_AS(load_checkpoint(temp_path("missing.ckpt")), doctest::Contains("missing.ckpt: cannot open"),
                       ag::Error);
}

TEST_CASE("a mismatched checkpoint loads nothing into the model") {
  Trained a;
  Checkpoint c = a.save();
  ag::Rng rng(8);
  MLP<float> wider({4, 9, 2}, Activation::tanh, rng);
  const std::vector<float> before = wider.parameter("0.weight").to_vector();
  const std::vector<float> before_last = wider.parameter("1.bias").to_vector();
  CHECK_THROWS_WITH_AS(load_module(c, wider),
                       doctest::Contains("tensor 'model.0.weight' has shape [8, 4] but [9, 4] is expected"), ag::Error);
  CHECK(wider.parameter("0.weight").to_vector() == before);
  CHECK(wider.parameter("1.bias").to_vector() == before_last);
  MLP<double> as_double({4, 8, 2}, Activation::tanh, rng);
  CHECK_THROWS_WITH_AS(load_module(c, as_double), doctest::Contains("is float32, expected float64"), ag::Error);
  MLP<float> deeper({4, 8, 8, 2}, Activation::tanh, rng);
  CHECK_THROWS_WITH_AS(load_module(c, deeper), doctest::Contains("tensor 'model.1.weight' has shape [2, 8] but [8, 8]"),
                       ag::Error);
  CHECK_THROWS_WITH_AS(load_module(c, deeper, "other."), doctest::Contains("no tensor named 'other.0.weight'"),
                       ag::Error);
  // A checkpoint with parameters the model does not have is another architecture.
  MLP<float> shallow({4, 2}, Activation::tanh, rng);
  Checkpoint narrow;
  save_module(narrow, shallow);
  narrow.put("model.1.weight", Tensor<float>::zeros({2, 2}));
  CHECK_THROWS_WITH_AS(load_module(narrow, shallow),
                       doctest::Contains("'model.1.weight', which the model does not have"), ag::Error);
}

TEST_CASE("a failed write leaves the previous checkpoint intact") {
  Trained a;
  const std::string path = temp_path("keep.ckpt");
  save_checkpoint(path, a.save());
  const std::vector<uint8_t> before = read_bytes(path);
  CHECK_THROWS_WITH_AS(save_checkpoint(temp_path("no/such/dir/x.ckpt"), a.save()), doctest::Contains("cannot create"),
                       ag::Error);
  CHECK(read_bytes(path) == before);
}

TEST_CASE("a write cut short by a file-size limit (disk full) fails clearly and keeps the previous checkpoint") {
  Trained a;
  const std::string path = temp_path("limited.ckpt");
  save_checkpoint(path, a.save());
  const std::vector<uint8_t> before = read_bytes(path);
  REQUIRE(before.size() > 1000);
  // In a child process (the limit is per process): at most half the checkpoint may be written.
  const pid_t child = fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    std::signal(SIGXFSZ, SIG_IGN);  // a short write returns EFBIG instead of killing the process
    const rlimit limit{before.size() / 2, before.size() / 2};
    if (setrlimit(RLIMIT_FSIZE, &limit) != 0) _exit(3);
    try {
      save_checkpoint(path, a.save());
    } catch (const ag::Error& e) {
      const std::string what = e.what();
      _exit(what.find("writing failed") != std::string::npos && what.find("File too large") != std::string::npos &&
                    what.find("the previous file, if any, is unchanged") != std::string::npos
                ? 0
                : 2);
    }
    _exit(1);  // the write succeeded past the limit
  }
  int status = 0;
  REQUIRE(waitpid(child, &status, 0) == child);
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 0);  // 1: no error, 2: an unclear one, 3: no limit set
  CHECK(read_bytes(path) == before);
  for (const auto& entry : std::filesystem::directory_iterator(MESHRET_TEST_TMP))
    CHECK(entry.path().filename().string().rfind("limited.ckpt.tmp", 0) == std::string::npos);  // nothing half-written left
}

TEST_CASE("stale temporary checkpoint files of stopped processes are removed, a running process's kept") {
  const fs::path dir = temp_path("stale_temps");
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string path = (dir / "run.ckpt").string();
  // A process that has ended (reaped, so its PID names nobody) and one that runs until killed.
  const pid_t gone = fork();
  REQUIRE(gone >= 0);
  if (gone == 0) _exit(0);
  REQUIRE(waitpid(gone, nullptr, 0) == gone);
  const pid_t alive = fork();
  REQUIRE(alive >= 0);
  if (alive == 0) {
    pause();
    _exit(0);
  }
  auto touch = [&](const std::string& name) { write_bytes((dir / name).string(), {1, 2, 3}); };
  const std::string of_gone = "run.ckpt.tmp." + std::to_string(gone), of_alive = "run.ckpt.tmp." + std::to_string(alive),
                    of_self = "run.ckpt.tmp." + std::to_string(getpid());
  for (const std::string& name : std::vector<std::string>{of_gone, of_alive, of_self, "run.ckpt", "run.ckpt.tmp.x1",
                                  "other.ckpt.tmp." + std::to_string(gone)})
    touch(name);
  std::vector<std::string> removed = remove_stale_checkpoint_temps(path);
  const bool again_empty = remove_stale_checkpoint_temps(path).empty();  // nothing more; the live one stays
  kill(alive, SIGKILL);
  waitpid(alive, nullptr, 0);
  CHECK(again_empty);
  std::sort(removed.begin(), removed.end());
  std::vector<std::string> expected{(dir / of_gone).string(), (dir / of_self).string()};
  std::sort(expected.begin(), expected.end());
  CHECK(removed == expected);
  std::vector<std::string> left;
  for (const auto& e : fs::directory_iterator(dir)) left.push_back(e.path().filename().string());
  std::sort(left.begin(), left.end());
  std::vector<std::string> kept{of_alive, "run.ckpt", "run.ckpt.tmp.x1", "other.ckpt.tmp." + std::to_string(gone)};
  std::sort(kept.begin(), kept.end());
  CHECK(left == kept);
  fs::remove_all(dir);
}

// fuzz_checkpoint found these two: dimensions below the 2^40 limit each made Shape::numel
// overflow int64 (UBSan: signed integer overflow) before the byte count was compared: six of
// 2^39 (ten seconds in), then, after a first fix that skipped shapes with a zero, two large ones
// before a zero (six minutes in). The files are the smallest such: one float tensor 'x', no data,
// no checksums.
TEST_CASE("fuzz finding: a checkpoint tensor whose dimensions multiply past int64 is refused") {
  auto file = [](const std::vector<int64_t>& dims) {
    std::vector<uint8_t> b;
    auto pod = [&b](auto v) {
      const auto* p = reinterpret_cast<const uint8_t*>(&v);
      b.insert(b.end(), p, p + sizeof(v));
    };
    for (char c : std::string("MESHRETC")) b.push_back(uint8_t(c));
    pod(uint32_t(1));  // version
    pod(uint32_t(0));  // metadata entries
    pod(uint64_t(1));  // tensors
    pod(uint32_t(1));
    b.push_back('x');
    pod(uint8_t(0));  // f32
    pod(uint8_t(dims.size()));
    for (int64_t d : dims) pod(d);
    pod(uint64_t(0));  // byte count
    pod(uint64_t(0));  // checksum
    return b;
  };
  auto error = [](const std::vector<uint8_t>& b) {
    try {
      (void)read_checkpoint_bytes(b, "huge.ckpt");
    } catch (const ag::Error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  const int64_t big = int64_t(1) << 39;
  const std::vector<uint8_t> six = file({big, big, big, big, big, big});
  REQUIRE(six.size() == 95);
  CHECK(error(six) ==
        "checkpoint huge.ckpt: tensor 'x' has shape [549755813888, 549755813888, 549755813888, 549755813888, "
        "549755813888, 549755813888], whose element count overflows (corrupt file)");
  // Not file({big, big, big, 0}): GCC 12.2 with AVX-512 (-march=native here) builds that vector
  // as {big, big, big, big} at -O2 and -O3 (a compiler bug: tools/compiler_checks/gcc12_slp_avx512.cpp,
  // which the configure step runs to turn the faulty pass off), which would test another shape
  // than the one named if the check were bypassed.
  std::vector<int64_t> then_zero(3, big);
  then_zero.push_back(0);
  CHECK(error(file(then_zero)) ==
        "checkpoint huge.ckpt: tensor 'x' has shape [549755813888, 549755813888, 549755813888, 0], whose element "
        "count overflows (corrupt file)");
  // Large but not overflowing: the file is too short for it.
  CHECK(error(file({int64_t(1) << 20, int64_t(1) << 20})) ==
        "checkpoint huge.ckpt: tensor 'x' holds 0 bytes, but shape [1048576, 1048576] of float32 needs 4398046511104");
}
