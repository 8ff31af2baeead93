// Loaders on damaged input: truncations at many points and random byte changes of valid files.
// Each read must either succeed with consistent data or fail with a message naming the file;
// none may crash (run under MESHRET_SANITIZE=ON to catch memory errors too).
#include "formats/bvh_file.h"
#include "formats/character_gltf.h"
#include "formats/character_npz.h"
#include "formats/character_obj.h"
#include "formats/mixamo_reduction.h"
#include "formats/npz.h"

#include "gltf_synth.h"
#include "mixamo_synth.h"
#include "synth_character.h"
#include "test_util.h"

#include <cstdlib>
#include <fstream>

using namespace geo;

namespace {
// MESHRET_FUZZ=<n> multiplies the number of damaged files and changes the seeds.
int fuzz_scale() {
  const char* e = std::getenv("MESHRET_FUZZ");
  return e ? std::max(1, std::atoi(e)) : 1;
}
std::string mutate(const std::string& s, std::mt19937& rng, int changes) {
  std::string m = s;
  std::uniform_int_distribution<size_t> pos(0, s.size() - 1);
  std::uniform_int_distribution<int> byte(0, 255);
  for (int i = 0; i < changes; ++i) m[pos(rng)] = static_cast<char>(byte(rng));
  return m;
}
void put(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}
std::string get(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}
}  // namespace

TEST_CASE("fuzz: BVH reader on truncated and mutated files") {
  geo_test::SynthOptions o;
  o.frames = 4;
  const std::string text = write_bvh_text(geo_test::synth_mixamo_bvh(o));
  std::mt19937 rng(91 + fuzz_scale());
  int ok = 0, failed = 0;
  for (size_t cut = 0; cut < text.size(); cut += 97) {
    const BvhReadResult r = read_bvh_text(text.substr(0, cut), "cut.bvh");
    if (r.ok()) {
      ++ok;
      CHECK(r.bvh.motion.cols() == r.bvh.channel_count());
    } else {
      ++failed;
      CHECK(r.error.find("cut.bvh") != std::string::npos);
    }
  }
  for (int i = 0; i < 300 * fuzz_scale(); ++i) {
    const BvhReadResult r = read_bvh_text(mutate(text, rng, 1 + i % 5), "mut.bvh");
    if (r.ok()) {
      ++ok;
      CHECK(r.bvh.motion.allFinite());
      CHECK(r.bvh.motion.cols() == r.bvh.channel_count());
      if (r.bvh.joint_count() > 0) (void)reduce_to_mixamo(r.bvh, "mut.bvh");
    } else {
      ++failed;
      CHECK(r.error.find("mut.bvh") != std::string::npos);
    }
  }
  MESSAGE("BVH: " << ok << " damaged files still read, " << failed << " refused");
  CHECK(failed > 0);
}

TEST_CASE("fuzz: npz reader and character loader on truncated and mutated files") {
  Character src = geo_test::synth_character();
  REQUIRE(finalize_character(src).empty());
  std::map<std::string, NpyArray> m;
  Eigen::MatrixX3d V = src.V;
  V.rowwise() -= src.skeleton.offsets.row(0);
  m["rest_vertices"] = npy_from_matrix(V);
  m["rest_faces"] = npy_from_matrix(src.F.cast<double>());
  m["skinning_weights"] = npy_from_matrix(src.W);
  m["skeleton"] = npy_from_matrix(src.skeleton.offsets);
  m["joint_names"] = npy_from_strings(std::vector<std::string>(mixamo_joint_names().begin(), mixamo_joint_names().end()));
  std::mt19937 rng(92 + fuzz_scale());
  int ok = 0, failed = 0;
  for (bool deflate : {false, true}) {
    const std::string bytes = npz_bytes(m, deflate);
    for (size_t cut = 0; cut < bytes.size(); cut += bytes.size() / 40 + 1) {
      const NpzReadResult r = read_npz_bytes(bytes.substr(0, cut), "cut.npz");
      CHECK_FALSE(r.ok());  // the directory sits at the end
      CHECK(r.error.find("cut.npz") != std::string::npos);
    }
    const std::string path = geo_test::tmp_path("mut.npz");
    for (int i = 0; i < 60 * fuzz_scale(); ++i) {
      put(path, mutate(bytes, rng, 1 + i % 4));
      const CharacterLoadResult r = load_character_npz(path);
      if (r.ok()) ++ok;
      else {
        ++failed;
        CHECK(r.error.find("mut.npz") != std::string::npos);
      }
    }
  }
  MESSAGE("npz: " << ok << " damaged files still loaded (changes outside the CRC-checked data), " << failed << " refused");
}

TEST_CASE("fuzz: OBJ and glTF loaders on truncated and mutated files") {
  Character src = geo_test::synth_character();
  REQUIRE(finalize_character(src).empty());
  std::mt19937 rng(93 + fuzz_scale());
  // OBJ.
  std::string obj;
  for (Eigen::Index v = 0; v < src.V.rows(); ++v)
    obj += "v " + std::to_string(src.V(v, 0)) + " " + std::to_string(src.V(v, 1)) + " " + std::to_string(src.V(v, 2)) + "\n";
  for (Eigen::Index f = 0; f < src.F.rows(); ++f)
    obj += "f " + std::to_string(src.F(f, 0) + 1) + " " + std::to_string(src.F(f, 1) + 1) + " " +
           std::to_string(src.F(f, 2) + 1) + "\n";
  ObjCharacterOptions oo;
  oo.skeleton = src.skeleton;
  const std::string op = geo_test::tmp_path("mut.obj");
  int ok = 0, failed = 0;
  for (int i = 0; i < 60 * fuzz_scale(); ++i) {
    const std::string bytes = i < 20 ? obj.substr(0, obj.size() * i / 20) : mutate(obj, rng, 1 + i % 5);
    put(op, bytes);
    const CharacterLoadResult r = load_character_obj(op, oo);
    if (r.ok()) ++ok;
    else {
      ++failed;
      CHECK(r.error.find("mut.obj") != std::string::npos);
    }
  }
  MESSAGE("OBJ: " << ok << " damaged files still loaded, " << failed << " refused");
  // glTF: a valid .glb of the synthetic character, then damaged.
  const std::string glb = get(geo_test::write_model(geo_test::synth_model(src), "fuzz_src.glb", true));
  const std::string gp = geo_test::tmp_path("mut.glb");
  ok = failed = 0;
  for (int i = 0; i < 80 * fuzz_scale(); ++i) {
    const std::string bytes = i < 20 ? glb.substr(0, glb.size() * i / 20) : mutate(glb, rng, 1 + i % 4);
    put(gp, bytes);
    const CharacterLoadResult r = load_character_gltf(gp);
    if (r.ok()) ++ok;
    else {
      ++failed;
      CHECK(r.error.find("mut.glb") != std::string::npos);
    }
  }
  MESSAGE("glTF: " << ok << " damaged files still loaded, " << failed << " refused");
}
