#include "formats/gltf_writer.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>

#include "files/atomic_file.h"
#include "files/extension.h"
#include "geometry/normals.h"
#include "geometry/rotation.h"

namespace geo {

namespace {

using nlohmann::json;

constexpr double kMetresPerUnit = 0.01;  // the project works in centimetres, glTF in metres
constexpr int kFloat = 5126, kUnsignedShort = 5123, kUnsignedInt = 5125;
constexpr int kArrayBuffer = 34962, kElementArrayBuffer = 34963;

// The binary buffer and the JSON that describes its pieces.
struct BufferBuilder {
  std::string bin;
  json views = json::array(), accessors = json::array();

  // Appends bytes as a new bufferView (4-byte aligned, as every component type here needs);
  // returns its index.
  int view(const void* data, size_t bytes, int target) {
    while (bin.size() % 4) bin.push_back('\0');
    json v = {{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", bytes}};
    if (target) v["target"] = target;
    bin.append(static_cast<const char*>(data), bytes);
    views.push_back(v);
    return int(views.size()) - 1;
  }
  // An accessor over a whole new view of count elements of `type` ("SCALAR", "VEC3", ...).
  template <class T>
  int accessor(const std::vector<T>& values, int component, const char* type, int components, int target,
               bool with_bounds = false) {
    const size_t count = values.size() / size_t(components);
    json a = {{"bufferView", view(values.data(), values.size() * sizeof(T), target)},
              {"componentType", component},
              {"count", count},
              {"type", type}};
    if (with_bounds) {  // required for POSITION and animation inputs
      std::vector<double> lo(components, INFINITY), hi(components, -INFINITY);
      for (size_t i = 0; i < count; ++i)
        for (int k = 0; k < components; ++k) {
          lo[k] = std::min(lo[k], double(values[i * components + k]));
          hi[k] = std::max(hi[k], double(values[i * components + k]));
        }
      a["min"] = lo;
      a["max"] = hi;
    }
    accessors.push_back(a);
    return int(accessors.size()) - 1;
  }
};

// Each vertex's non-zero weights, largest first, in sets of four joints and four weights.
struct Influences {
  int sets = 1;
  std::vector<std::vector<uint16_t>> joints;  // per set: V x 4
  std::vector<std::vector<float>> weights;    // per set: V x 4
};

Influences influences(const Eigen::MatrixXd& W) {
  const Eigen::Index V = W.rows(), J = W.cols();
  int most = 1;
  for (Eigen::Index v = 0; v < V; ++v) most = std::max(most, int((W.row(v).array() > 0).count()));
  Influences in;
  in.sets = (most + 3) / 4;
  in.joints.assign(in.sets, std::vector<uint16_t>(size_t(V) * 4, 0));
  in.weights.assign(in.sets, std::vector<float>(size_t(V) * 4, 0.0f));
  std::vector<int> order(J);
  for (Eigen::Index v = 0; v < V; ++v) {
    for (int j = 0; j < J; ++j) order[j] = j;
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return W(v, a) > W(v, b); });
    for (int k = 0; k < J && W(v, order[k]) > 0; ++k) {
      in.joints[k / 4][size_t(v) * 4 + k % 4] = uint16_t(order[k]);
      in.weights[k / 4][size_t(v) * 4 + k % 4] = float(W(v, order[k]));
    }
  }
  return in;
}

std::string base64(const std::string& bytes) {
  static const char* digits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (size_t i = 0; i < bytes.size(); i += 3) {
    const size_t n = std::min<size_t>(3, bytes.size() - i);
    uint32_t v = 0;
    for (size_t k = 0; k < 3; ++k) v = (v << 8) | (k < n ? uint8_t(bytes[i + k]) : 0);
    for (size_t k = 0; k < 4; ++k) out.push_back(k <= n ? digits[(v >> (18 - 6 * k)) & 63] : '=');
  }
  return out;
}

void put_u32(std::string& out, uint32_t v) {
  for (int s = 0; s < 32; s += 8) out.push_back(char((v >> s) & 0xff));  // little-endian
}

// The GLB container: a 12-byte header, the JSON chunk padded with spaces and the BIN chunk
// padded with zeros, each to a multiple of four bytes.
std::string glb_bytes(std::string json_text, std::string bin) {
  while (json_text.size() % 4) json_text.push_back(' ');
  while (bin.size() % 4) bin.push_back('\0');
  std::string out = "glTF";
  put_u32(out, 2);
  put_u32(out, uint32_t(12 + 8 + json_text.size() + 8 + bin.size()));
  put_u32(out, uint32_t(json_text.size()));
  out += "JSON";
  out += json_text;
  put_u32(out, uint32_t(bin.size()));
  out += std::string("BIN\0", 4);
  out += bin;
  return out;
}

}  // namespace

std::string write_gltf(const std::string& path, const Character& c, const MixamoClip* clip,
                       const GltfWriteOptions& options) {
  const std::string ext = files::lower_extension(path);
  if (ext != ".glb" && ext != ".gltf") return path + ": a glTF file must end in .glb or .gltf";
  const int J = c.skeleton.joint_count();
  if (J != kMixamoJoints || c.W.cols() != J || c.W.rows() != c.V.rows() || c.rest_joints.rows() != J)
    return path + ": the character is not a finalised 22-joint character";
  if (clip && (clip->skeleton.joint_count() != J || clip->Q.rows() != Eigen::Index(clip->frame_count()) * J ||
               clip->frame_count() < 1))
    return path + ": the clip is not a 22-joint clip with frames";
  if (clip && (!clip->Q.allFinite() || !clip->root.allFinite()))
    return path + ": the clip holds non-finite values";
  const double s = kMetresPerUnit;
  BufferBuilder buf;

  // Mesh.
  const Eigen::MatrixX3d N = vertex_normals(c.V, c.F);
  std::vector<float> positions, normals;
  for (Eigen::Index v = 0; v < c.V.rows(); ++v) {
    Eigen::Vector3d n = N.row(v).transpose();
    if (n.norm() < 0.5) n = Eigen::Vector3d::UnitY();  // a vertex on no triangle
    for (int k = 0; k < 3; ++k) {
      positions.push_back(float(c.V(v, k) * s));
      normals.push_back(float(n[k]));
    }
  }
  std::vector<uint32_t> indices;
  for (Eigen::Index f = 0; f < c.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) indices.push_back(uint32_t(c.F(f, k)));
  json attributes = {{"POSITION", buf.accessor(positions, kFloat, "VEC3", 3, kArrayBuffer, true)},
                     {"NORMAL", buf.accessor(normals, kFloat, "VEC3", 3, kArrayBuffer)}};
  const Influences in = influences(c.W);
  for (int set = 0; set < in.sets; ++set) {
    attributes["JOINTS_" + std::to_string(set)] = buf.accessor(in.joints[set], kUnsignedShort, "VEC4", 4, kArrayBuffer);
    attributes["WEIGHTS_" + std::to_string(set)] = buf.accessor(in.weights[set], kFloat, "VEC4", 4, kArrayBuffer);
  }
  const int index_accessor = buf.accessor(indices, kUnsignedInt, "SCALAR", 1, kElementArrayBuffer);

  // Joints: nodes 0..21, the mesh node 22. The rest pose has no rotations (T-pose convention), so
  // joint j's bind matrix is a translation to its rest position.
  json nodes = json::array();
  std::vector<float> inverse_binds;
  for (int j = 0; j < J; ++j) {
    json node = {{"name", c.skeleton.names[j]},
                 {"translation", {c.skeleton.offsets(j, 0) * s, c.skeleton.offsets(j, 1) * s, c.skeleton.offsets(j, 2) * s}}};
    json children = json::array();
    for (int k = 0; k < J; ++k)
      if (c.skeleton.parents[k] == j) children.push_back(k);
    if (!children.empty()) node["children"] = children;
    nodes.push_back(node);
    Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
    M.block<3, 1>(0, 3) = -c.rest_joints.row(j).transpose() * s;
    for (int col = 0; col < 4; ++col)
      for (int r = 0; r < 4; ++r) inverse_binds.push_back(float(M(r, col)));  // column-major
  }
  const std::string name = c.name.empty() ? "character" : c.name;
  nodes.push_back({{"name", name}, {"mesh", 0}, {"skin", 0}});
  std::vector<int> skin_joints(J);
  for (int j = 0; j < J; ++j) skin_joints[j] = j;

  // Arrays of one object are spelled json::array(...): a braced list of a single json value is a
  // copy of that value for some compilers (clang 14 made "buffers" an object), not an array.
  const json primitive = {{"attributes", attributes}, {"indices", index_accessor}, {"mode", 4}};
  const json skin = {{"joints", skin_joints},
                     {"skeleton", 0},
                     {"inverseBindMatrices", buf.accessor(inverse_binds, kFloat, "MAT4", 16, 0)}};
  json gltf = {
      {"asset", {{"version", "2.0"}, {"generator", "meshret"}}},
      {"scene", 0},
      {"scenes", json::array({json{{"name", name}, {"nodes", {0, J}}}})},
      {"nodes", nodes},
      {"meshes", json::array({json{{"name", name}, {"primitives", json::array({primitive})}}})},
      {"skins", json::array({skin})},
  };

  if (clip) {
    const int T = clip->frame_count();
    std::vector<float> times(T);
    for (int t = 0; t < T; ++t) times[t] = float(t * clip->frame_time);
    const int input = buf.accessor(times, kFloat, "SCALAR", 1, 0, true);
    json samplers = json::array(), channels = json::array();
    auto channel = [&](int output, int node, const char* path_name) {
      samplers.push_back({{"input", input}, {"output", output}, {"interpolation", "LINEAR"}});
      channels.push_back({{"sampler", int(samplers.size()) - 1}, {"target", {{"node", node}, {"path", path_name}}}});
    };
    for (int j = 0; j < J; ++j) {
      std::vector<float> xyzw;
      Eigen::Vector4d previous(1, 0, 0, 0);
      for (int t = 0; t < T; ++t) {
        Eigen::Vector4d q = clip->Q.row(Eigen::Index(t) * J + j).transpose().normalized();  // w, x, y, z
        if (q.dot(previous) < 0) q = -q;
        previous = q;
        for (int k : {1, 2, 3, 0}) xyzw.push_back(float(q[k]));
      }
      channel(buf.accessor(xyzw, kFloat, "VEC4", 4, 0), j, "rotation");
    }
    std::vector<float> root;
    for (int t = 0; t < T; ++t)
      for (int k = 0; k < 3; ++k) root.push_back(float(clip->root(t, k) * s));
    channel(buf.accessor(root, kFloat, "VEC3", 3, 0), 0, "translation");
    gltf["animations"] = json::array({json{{"name", options.animation_name}, {"samplers", samplers}, {"channels", channels}}});
  }
  gltf["bufferViews"] = buf.views;
  gltf["accessors"] = buf.accessors;
  json buffer = {{"byteLength", buf.bin.size()}};
  if (ext == ".gltf") buffer["uri"] = "data:application/octet-stream;base64," + base64(buf.bin);
  gltf["buffers"] = json::array({buffer});
  const std::string text = gltf.dump();
  return files::write_file_atomically(path, ext == ".glb" ? glb_bytes(text, buf.bin) : text);
}

}  // namespace geo
