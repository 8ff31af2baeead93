#include "formats/weights_file.h"

#include "files/atomic_file.h"

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

#include "files/input_file.h"

namespace geo {

namespace {
int joint_index(const std::string& name) {
  const std::string n = strip_joint_prefix(name);
  for (int k = 0; k < kMixamoJoints; ++k)
    if (mixamo_joint_names()[k] == n) return k;
  return -1;
}
bool to_double(const std::string& s, double& v) {
  const char* b = s.data();
  if (!s.empty() && *b == '+') ++b;
  auto r = std::from_chars(b, s.data() + s.size(), v);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}
}  // namespace

WeightsReadResult read_weights_file(const std::string& path, long expected_vertices) {
  WeightsReadResult res;
  std::ifstream in = files::open_input_file(path);
  if (!in) {
    res.error = files::cannot_open_message(path);
    return res;
  }
  auto fail = [&](int line, const std::string& what) {
    res.error = path + ":" + std::to_string(line) + ": " + what;
    res.file = WeightsFile{};
    return res;
  };
  std::string line;
  int ln = 0;
  bool header = false;
  long nverts = -1;
  Eigen::MatrixX3d offsets = Eigen::MatrixX3d::Zero(kMixamoJoints, 3);
  std::vector<int> joint_line(kMixamoJoints, 0);
  std::vector<char> seen;
  int joints_given = 0;
  while (std::getline(in, line)) {
    ++ln;
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream ss(line);
    std::vector<std::string> tok;
    for (std::string t; ss >> t;) tok.push_back(t);
    if (tok.empty()) continue;
    if (!header) {
      if (tok.size() != 2 || tok[0] != "meshret_weights")
        return fail(ln, "expected the header 'meshret_weights 1', found '" + tok[0] + "'");
      if (tok[1] != "1") return fail(ln, "unsupported weights file version " + tok[1] + " (this reader knows version 1)");
      header = true;
      continue;
    }
    if (tok[0] == "joint") {
      if (tok.size() != 6) return fail(ln, "expected 'joint <name> <parent|-> <x> <y> <z>'");
      const int k = joint_index(tok[1]);
      if (k < 0) return fail(ln, "unknown joint '" + tok[1] + "' (not one of the 22 Mixamo joints)");
      if (joint_line[k]) return fail(ln, "joint '" + tok[1] + "' given twice (first on line " + std::to_string(joint_line[k]) + ")");
      const int p = tok[2] == "-" ? -1 : joint_index(tok[2]);
      if (p != mixamo_parents()[k])
        return fail(ln, "joint '" + tok[1] + "' has parent '" + tok[2] + "', expected '" +
                            (mixamo_parents()[k] < 0 ? std::string("-") : mixamo_joint_names()[mixamo_parents()[k]]) + "'");
      for (int a = 0; a < 3; ++a) {
        double v;
        if (!to_double(tok[3 + a], v) || !std::isfinite(v))
          return fail(ln, "joint '" + tok[1] + "': bad offset value '" + tok[3 + a] + "'");
        offsets(k, a) = v;
      }
      joint_line[k] = ln;
      ++joints_given;
    } else if (tok[0] == "vertices") {
      if (nverts >= 0) return fail(ln, "'vertices' given twice");
      if (tok.size() != 2 || std::from_chars(tok[1].data(), tok[1].data() + tok[1].size(), nverts).ec != std::errc() ||
          nverts <= 0)
        return fail(ln, "expected 'vertices <count>' with a positive count");
      if (expected_vertices >= 0 && nverts != expected_vertices)
        return fail(ln, "gives weights for " + std::to_string(nverts) + " vertices, the mesh has " +
                            std::to_string(expected_vertices));
      if (nverts > 50000000) return fail(ln, "implausible vertex count " + std::to_string(nverts));
      res.file.W = Eigen::MatrixXd::Zero(nverts, kMixamoJoints);
      seen.assign(nverts, 0);
    } else if (tok[0] == "w") {
      if (nverts < 0) return fail(ln, "'w' line before the 'vertices' line");
      long v;
      if (tok.size() < 4 || tok.size() % 2 != 0 ||
          std::from_chars(tok[1].data(), tok[1].data() + tok[1].size(), v).ec != std::errc())
        return fail(ln, "expected 'w <vertex> <joint> <weight> [<joint> <weight> ...]'");
      if (v < 0 || v >= nverts)
        return fail(ln, "vertex index " + std::to_string(v) + " out of range 0.." + std::to_string(nverts - 1));
      if (seen[v]) return fail(ln, "vertex " + std::to_string(v) + " has a second 'w' line");
      seen[v] = 1;
      for (size_t i = 2; i + 1 < tok.size(); i += 2) {
        const int k = joint_index(tok[i]);
        if (k < 0) return fail(ln, "unknown joint '" + tok[i] + "'");
        double w;
        if (!to_double(tok[i + 1], w) || !std::isfinite(w) || w < 0)
          return fail(ln, "vertex " + std::to_string(v) + ", joint " + tok[i] + ": bad weight '" + tok[i + 1] + "'");
        res.file.W(v, k) += w;
      }
    } else {
      return fail(ln, "unknown keyword '" + tok[0] + "'");
    }
  }
  if (!header) return fail(ln, "empty file (no 'meshret_weights 1' header)");
  if (nverts < 0) return fail(ln, "no 'vertices' line");
  if (joints_given > 0 && joints_given != kMixamoJoints) {
    std::string missing;
    for (int k = 0; k < kMixamoJoints; ++k)
      if (!joint_line[k]) missing += (missing.empty() ? "" : ", ") + mixamo_joint_names()[k];
    return fail(ln, "joints missing from the skeleton: " + missing);
  }
  for (long v = 0; v < nverts; ++v)
    if (!seen[v]) return fail(ln, "vertex " + std::to_string(v) + " has no 'w' line");
  if (joints_given == kMixamoJoints) {
    res.file.has_skeleton = true;
    res.file.skeleton = make_mixamo_skeleton(offsets);
  }
  return res;
}

std::string write_weights_file(const std::string& path, const Eigen::MatrixXd& W, const Skeleton* s) {
  if (W.cols() != kMixamoJoints) return path + ": weights must have 22 columns";
  std::ostringstream out;  // written whole, atomically: a failed write leaves no half file
  out.precision(9);
  out << "meshret_weights 1\n";
  if (s) {
    for (int k = 0; k < kMixamoJoints; ++k)
      out << "joint " << s->names[k] << ' ' << (s->parents[k] < 0 ? std::string("-") : s->names[s->parents[k]]) << ' '
          << s->offsets(k, 0) << ' ' << s->offsets(k, 1) << ' ' << s->offsets(k, 2) << '\n';
  }
  out << "vertices " << W.rows() << '\n';
  for (Eigen::Index v = 0; v < W.rows(); ++v) {
    out << "w " << v;
    for (int k = 0; k < kMixamoJoints; ++k)
      if (W(v, k) != 0) out << ' ' << mixamo_joint_names()[k] << ' ' << W(v, k);
    out << '\n';
  }
  return files::write_file_atomically(path, out.str());
}

}  // namespace geo
