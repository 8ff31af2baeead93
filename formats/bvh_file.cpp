#include "formats/bvh_file.h"

#include "files/atomic_file.h"
#include "geometry/forward_kinematics.h"
#include "files/input_file.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace geo {

const char* bvh_channel_name(BvhChannel c) {
  static const char* names[] = {"Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation"};
  return names[static_cast<int>(c)];
}

int BvhFile::channel_count() const {
  int c = 0;
  for (const auto& j : joints) c += static_cast<int>(j.channels.size());
  return c;
}

std::vector<int> BvhFile::channel_offsets() const {
  std::vector<int> off(joints.size());
  int c = 0;
  for (size_t j = 0; j < joints.size(); ++j) {
    off[j] = c;
    c += static_cast<int>(joints[j].channels.size());
  }
  return off;
}

std::vector<int> BvhFile::parents() const {
  std::vector<int> p(joints.size());
  for (size_t j = 0; j < joints.size(); ++j) p[j] = joints[j].parent;
  return p;
}

namespace {

struct Token {
  std::string text;
  int line;
};

// Splits into whitespace-separated tokens with their 1-based line numbers; '\r' counts as
// whitespace, so CRLF and LF read alike.
void tokenize(const std::string& text, std::vector<Token>& tokens) {
  int line = 1;
  size_t i = 0, n = text.size();
  while (i < n) {
    const char c = text[i];
    if (c == '\n') {
      ++line;
      ++i;
      continue;
    }
    if (c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v') {
      ++i;
      continue;
    }
    size_t j = i;
    while (j < n && !(text[j] == ' ' || text[j] == '\t' || text[j] == '\r' || text[j] == '\n' ||
                      text[j] == '\f' || text[j] == '\v'))
      ++j;
    tokens.push_back({text.substr(i, j - i), line});
    i = j;
  }
}

bool parse_double(const std::string& s, double& out) {
  const char* b = s.data();
  const char* e = b + s.size();
  if (b != e && *b == '+') ++b;
  auto r = std::from_chars(b, e, out);
  return r.ec == std::errc() && r.ptr == e;
}

bool parse_int(const std::string& s, long& out) {
  auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

struct ParseError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class Parser {
 public:
  Parser(const std::vector<Token>& t, const std::string& name) : t_(t), name_(name) {}

  [[noreturn]] void fail(int line, const std::string& what) const {
    throw ParseError(name_ + ":" + std::to_string(line) + ": " + what);
  }
  int line() const { return pos_ < t_.size() ? t_[pos_].line : (t_.empty() ? 1 : t_.back().line); }
  bool at_end() const { return pos_ >= t_.size(); }
  const std::string& peek() const {
    static const std::string empty;
    return pos_ < t_.size() ? t_[pos_].text : empty;
  }
  const Token& next(const char* expecting) {
    if (pos_ >= t_.size()) fail(line(), std::string("unexpected end of file, expecting ") + expecting);
    return t_[pos_++];
  }
  void expect(const std::string& word) {
    const Token& k = next(("'" + word + "'").c_str());
    if (k.text != word) fail(k.line, "expected '" + word + "', found '" + k.text + "'");
  }
  double number(const char* what) {
    const Token& k = next(what);
    double v;
    if (!parse_double(k.text, v)) fail(k.line, std::string("expected a number for ") + what + ", found '" + k.text + "'");
    if (!std::isfinite(v)) fail(k.line, std::string("non-finite value '") + k.text + "' for " + what);
    return v;
  }
  // Rest of the line of the keyword just read: the joint name (may hold spaces).
  std::string rest_of_line(int keyword_line) {
    std::string name;
    while (pos_ < t_.size() && t_[pos_].line == keyword_line) {
      if (!name.empty()) name += ' ';
      name += t_[pos_++].text;
    }
    if (name.empty()) fail(keyword_line, "joint without a name");
    if (name == "{") fail(keyword_line, "joint without a name");
    return name;
  }

  void joint(BvhFile& bvh, int parent, int keyword_line, int depth = 0) {
    // The hierarchy is parsed recursively; real skeletons are a few dozen deep.
    if (depth > 1000) fail(keyword_line, "joint hierarchy deeper than 1000 levels");
    BvhJoint jt;
    jt.parent = parent;
    jt.name = rest_of_line(keyword_line);
    for (const auto& other : bvh.joints)
      if (other.name == jt.name) fail(keyword_line, "duplicate joint name '" + jt.name + "'");
    const int self = static_cast<int>(bvh.joints.size());
    expect("{");
    bool have_offset = false, have_channels = false;
    bvh.joints.push_back(jt);
    while (true) {
      const Token& k = next("'}' closing joint");
      if (k.text == "}") break;
      if (k.text == "OFFSET") {
        Eigen::Vector3d o;
        for (int a = 0; a < 3; ++a) o[a] = number(("OFFSET of joint '" + jt.name + "'").c_str());
        bvh.joints[self].offset = o;
        have_offset = true;
      } else if (k.text == "CHANNELS") {
        const Token& cnt = next("channel count");
        long n;
        if (!parse_int(cnt.text, n) || n < 0 || n > 6)
          fail(cnt.line, "joint '" + jt.name + "': bad channel count '" + cnt.text + "' (0 to 6)");
        std::vector<BvhChannel> ch;
        bool seen[6] = {false, false, false, false, false, false};
        for (long c = 0; c < n; ++c) {
          if (at_end() || t_[pos_].line != cnt.line)
            fail(cnt.line, "joint '" + jt.name + "': CHANNELS says " + std::to_string(n) + " but lists " +
                               std::to_string(c));
          const Token& cn = next("channel name");
          int id = -1;
          for (int q = 0; q < 6; ++q)
            if (cn.text == bvh_channel_name(static_cast<BvhChannel>(q))) id = q;
          if (id < 0) fail(cn.line, "joint '" + jt.name + "': unknown channel '" + cn.text + "'");
          if (seen[id]) fail(cn.line, "joint '" + jt.name + "': channel '" + cn.text + "' listed twice");
          seen[id] = true;
          ch.push_back(static_cast<BvhChannel>(id));
        }
        if (!at_end() && t_[pos_].line == cnt.line)
          fail(cnt.line, "joint '" + jt.name + "': CHANNELS says " + std::to_string(n) + " but lists more ('" +
                             t_[pos_].text + "')");
        bvh.joints[self].channels = ch;
        have_channels = true;
      } else if (k.text == "JOINT") {
        joint(bvh, self, k.line, depth + 1);
      } else if (k.text == "End") {
        expect("Site");
        expect("{");
        expect("OFFSET");
        Eigen::Vector3d o;
        for (int a = 0; a < 3; ++a) o[a] = number(("End Site OFFSET of joint '" + jt.name + "'").c_str());
        expect("}");
        bvh.joints[self].has_end_site = true;
        bvh.joints[self].end_site = o;
      } else {
        fail(k.line, "joint '" + jt.name + "': unexpected '" + k.text + "'");
      }
    }
    if (!have_offset) fail(keyword_line, "joint '" + jt.name + "' has no OFFSET");
    (void)have_channels;  // a joint without CHANNELS has none (allowed)
  }

  void parse(BvhFile& bvh, const BvhReadOptions& opt, std::vector<std::string>& warnings) {
    if (at_end()) fail(1, "empty file");
    expect("HIERARCHY");
    const Token& r = next("ROOT");
    if (r.text != "ROOT") fail(r.line, "expected 'ROOT', found '" + r.text + "'");
    joint(bvh, -1, r.line);
    if (peek() == "ROOT") fail(line(), "second ROOT: only files with one root are supported");
    expect("MOTION");
    // "Frames:" N  (also "Frames:N")
    const Token& f = next("'Frames:'");
    long frames = -1;
    if (f.text == "Frames:") {
      const Token& v = next("frame count");
      if (!parse_int(v.text, frames) || frames < 0) fail(v.line, "bad frame count '" + v.text + "'");
    } else if (f.text.rfind("Frames:", 0) == 0) {
      if (!parse_int(f.text.substr(7), frames) || frames < 0) fail(f.line, "bad frame count '" + f.text + "'");
    } else {
      fail(f.line, "expected 'Frames:', found '" + f.text + "'");
    }
    const Token& ft1 = next("'Frame Time:'");
    if (ft1.text != "Frame") fail(ft1.line, "expected 'Frame Time:', found '" + ft1.text + "'");
    const Token& ft2 = next("'Time:'");
    double ft;
    if (ft2.text == "Time:") {
      ft = number("frame time");
    } else if (ft2.text.rfind("Time:", 0) == 0 && parse_double(ft2.text.substr(5), ft)) {
    } else {
      fail(ft2.line, "expected 'Time:', found '" + ft2.text + "'");
    }
    if (!(ft > 0)) fail(ft2.line, "frame time must be positive, found " + std::to_string(ft));
    if (opt.snap_frame_time) {
      const double r = std::round(1.0 / ft);
      if (r >= 1 && std::abs(ft - 1.0 / r) <= opt.snap_tolerance * ft) ft = 1.0 / r;
    }
    bvh.frame_time = ft;

    const int C = bvh.channel_count();
    const std::vector<int> off = bvh.channel_offsets();
    // Channel column -> (joint, channel) for messages.
    std::vector<std::pair<int, int>> who(C);
    for (size_t j = 0; j < bvh.joints.size(); ++j)
      for (size_t c = 0; c < bvh.joints[j].channels.size(); ++c) who[off[j] + c] = {static_cast<int>(j), static_cast<int>(c)};
    // Values are collected first and the matrix sized at the end, so that a frame count the
    // file cannot hold ends in "truncated" instead of a huge allocation.
    const size_t remaining = t_.size() - pos_;
    std::vector<double> values;
    values.reserve(std::min(remaining, static_cast<size_t>(frames) * static_cast<size_t>(std::max(C, 1))));
    for (long t = 0; t < frames; ++t) {
      if (at_end())
        fail(line(), "file ends after " + std::to_string(t) + " of " + std::to_string(frames) + " frames (truncated)");
      const int ln = t_[pos_].line;
      int c = 0;
      while (pos_ < t_.size() && t_[pos_].line == ln) {
        const Token& k = t_[pos_++];
        if (c >= C)
          fail(ln, "frame " + std::to_string(t) + " has more than the " + std::to_string(C) + " values the hierarchy declares");
        double v;
        const auto& jc = who[c];
        const std::string where = "frame " + std::to_string(t) + ", value " + std::to_string(c + 1) + " (joint '" +
                                  bvh.joints[jc.first].name + "' " +
                                  bvh_channel_name(bvh.joints[jc.first].channels[jc.second]) + ")";
        if (!parse_double(k.text, v)) fail(ln, where + ": not a number: '" + k.text + "'");
        if (!std::isfinite(v)) fail(ln, where + ": non-finite value '" + k.text + "'");
        values.push_back(v);
        ++c;
      }
      if (c != C)
        fail(ln, "frame " + std::to_string(t) + " has " + std::to_string(c) + " values, the hierarchy declares " +
                     std::to_string(C) + " channels");
    }
    bvh.motion.resize(frames, C);
    for (long t = 0; t < frames; ++t)
      for (int c = 0; c < C; ++c) bvh.motion(t, c) = values[static_cast<size_t>(t) * C + c];
    if (!at_end()) {
      int extra = 0;
      const int first = line();
      for (size_t p = pos_; p < t_.size(); ++p)
        if (p == pos_ || t_[p].line != t_[p - 1].line) ++extra;
      warnings.push_back(name_ + ":" + std::to_string(first) + ": " + std::to_string(extra) +
                         " line(s) after the declared " + std::to_string(frames) + " frames ignored");
    }
    if (frames == 0) warnings.push_back(name_ + ": the file declares 0 frames");
  }

 private:
  const std::vector<Token>& t_;
  const std::string& name_;
  size_t pos_ = 0;
};

}  // namespace

BvhReadResult read_bvh_text(const std::string& text, const std::string& name, const BvhReadOptions& options) {
  BvhReadResult res;
  std::vector<Token> tokens;
  tokenize(text, tokens);
  Parser p(tokens, name);
  try {
    p.parse(res.bvh, options, res.warnings);
  } catch (const ParseError& e) {
    res.error = e.what();
    res.bvh = BvhFile{};
  }
  return res;
}

BvhReadResult read_bvh(const std::string& path, const BvhReadOptions& options) {
  std::string bytes;
  if (std::string e = files::read_input_file(path, bytes); !e.empty()) {
    BvhReadResult r;
    r.error = e;
    return r;
  }
  return read_bvh_text(bytes, path, options);
}

namespace {
void put_number(std::string& out, double v, int decimals) {
  char buf[64];
  if (std::abs(v) < 0.5 * std::pow(10.0, -decimals)) v = 0.0;  // no "-0.000000"
  auto r = std::to_chars(buf, buf + sizeof(buf), v, std::chars_format::fixed, decimals);
  out.append(buf, r.ptr);
}

void write_joint(std::string& out, const BvhFile& bvh, const std::vector<std::vector<int>>& children, int j,
                 int depth, int decimals) {
  const BvhJoint& jt = bvh.joints[j];
  const std::string ind(depth, '\t');
  out += ind + (jt.parent < 0 ? "ROOT " : "JOINT ") + jt.name + "\n" + ind + "{\n";
  out += ind + "\tOFFSET ";
  for (int a = 0; a < 3; ++a) {
    if (a) out += ' ';
    put_number(out, jt.offset[a], decimals);
  }
  out += "\n";
  out += ind + "\tCHANNELS " + std::to_string(jt.channels.size());
  for (BvhChannel c : jt.channels) out += std::string(" ") + bvh_channel_name(c);
  out += "\n";
  for (int c : children[j]) write_joint(out, bvh, children, c, depth + 1, decimals);
  if (jt.has_end_site || children[j].empty()) {
    // Leaves need an End Site for importers; invent one along the bone when there is none.
    Eigen::Vector3d e = jt.end_site;
    if (!jt.has_end_site) {
      e = 0.5 * jt.offset;
      if (e.norm() < 1e-9) e = Eigen::Vector3d(0, 1, 0);
    }
    out += ind + "\tEnd Site\n" + ind + "\t{\n" + ind + "\t\tOFFSET ";
    for (int a = 0; a < 3; ++a) {
      if (a) out += ' ';
      put_number(out, e[a], decimals);
    }
    out += "\n" + ind + "\t}\n";
  }
  out += ind + "}\n";
}
}  // namespace

std::string write_bvh_text(const BvhFile& bvh, const BvhWriteOptions& options) {
  std::string out;
  const int C = bvh.channel_count();
  out.reserve(static_cast<size_t>(bvh.frame_count()) * C * 12 + 4096);
  out += "HIERARCHY\n";
  const auto children = joint_children(bvh.parents());
  if (!bvh.joints.empty()) write_joint(out, bvh, children, 0, 0, options.decimals);
  out += "MOTION\nFrames: " + std::to_string(bvh.frame_count()) + "\nFrame Time: ";
  put_number(out, bvh.frame_time, std::max(6, options.decimals));
  out += "\n";
  // The hierarchy is written depth-first, and a reader assigns the motion columns in that order:
  // the columns go out in the same order, whatever the order of bvh.joints.
  std::vector<int> columns;
  const std::vector<int> first = bvh.channel_offsets();
  std::vector<int> stack;
  if (!bvh.joints.empty()) stack.push_back(0);
  while (!stack.empty()) {
    const int j = stack.back();
    stack.pop_back();
    for (size_t c = 0; c < bvh.joints[j].channels.size(); ++c) columns.push_back(first[j] + int(c));
    for (auto it = children[j].rbegin(); it != children[j].rend(); ++it) stack.push_back(*it);
  }
  for (int t = 0; t < bvh.frame_count(); ++t) {
    for (int c = 0; c < C; ++c) {
      if (c) out += ' ';
      put_number(out, bvh.motion(t, columns[c]), options.decimals);
    }
    out += "\n";
  }
  return out;
}

std::string write_bvh(const std::string& path, const BvhFile& bvh, const BvhWriteOptions& options) {
  if (bvh.joints.empty()) return path + ": refusing to write a BVH without joints";
  if (bvh.motion.cols() != bvh.channel_count())
    return path + ": motion has " + std::to_string(bvh.motion.cols()) + " columns, the hierarchy " +
           std::to_string(bvh.channel_count()) + " channels";
  if (!bvh.motion.allFinite()) return path + ": motion holds non-finite values";
  return files::write_file_atomically(path, write_bvh_text(bvh, options));
}

void bvh_pose(const BvhFile& bvh, Eigen::MatrixX4d& Q, Eigen::MatrixX3d& L) {
  const int J = bvh.joint_count(), T = bvh.frame_count();
  const std::vector<int> off = bvh.channel_offsets();
  Q.resize(static_cast<Eigen::Index>(T) * J, 4);
  L.resize(static_cast<Eigen::Index>(T) * J, 3);
  const double deg = M_PI / 180.0;
  for (int t = 0; t < T; ++t) {
    for (int j = 0; j < J; ++j) {
      const BvhJoint& jt = bvh.joints[j];
      Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
      Eigen::Vector3d l = jt.offset;
      for (size_t c = 0; c < jt.channels.size(); ++c) {
        const double v = bvh.motion(t, off[j] + c);
        const int id = static_cast<int>(jt.channels[c]);
        if (id < 3) l[id] = v;
        else R = R * axis_rotation(static_cast<Axis>(id - 3), v * deg);
      }
      const Eigen::Index row = static_cast<Eigen::Index>(t) * J + j;
      Q.row(row) = quat_to_row(matrix_to_quat(R)).transpose();
      L.row(row) = l.transpose();
    }
  }
}

void bvh_set_pose(BvhFile& bvh, const Eigen::MatrixX4d& Q, const Eigen::MatrixX3d& L) {
  const int J = bvh.joint_count();
  if (J == 0 || Q.rows() % J != 0 || L.rows() != Q.rows())
    throw std::invalid_argument("bvh_set_pose: Q has " + std::to_string(Q.rows()) + " rows, L " +
                                std::to_string(L.rows()) + ", for " + std::to_string(J) + " joints");
  const int T = static_cast<int>(Q.rows() / J);
  const std::vector<int> off = bvh.channel_offsets();
  bvh.motion.setZero(T, bvh.channel_count());
  const double rad = 180.0 / M_PI;
  for (int t = 0; t < T; ++t) {
    for (int j = 0; j < J; ++j) {
      const BvhJoint& jt = bvh.joints[j];
      const Eigen::Index row = static_cast<Eigen::Index>(t) * J + j;
      std::array<Axis, 3> axes{};
      std::array<int, 3> col{};
      int nrot = 0;
      for (size_t c = 0; c < jt.channels.size(); ++c) {
        const int id = static_cast<int>(jt.channels[c]);
        if (id < 3) {
          bvh.motion(t, off[j] + c) = L(row, id);
        } else if (nrot < 3) {
          axes[nrot] = static_cast<Axis>(id - 3);
          col[nrot++] = off[j] + static_cast<int>(c);
        }
      }
      if (nrot == 3) {
        const Eigen::Vector3d e =
            matrix_to_euler(quat_to_matrix(quat_from_row(Q.row(row).transpose())), EulerOrder{axes, false});
        for (int a = 0; a < 3; ++a) bvh.motion(t, col[a]) = e[a] * rad;
      } else if (nrot > 0) {
        // Fewer than three rotation channels cannot hold a general rotation: take the angle about
        // each listed axis from the axis-angle vector (exact when the rotation is about those axes).
        const Eigen::Vector3d aa = quat_to_axis_angle(quat_from_row(Q.row(row).transpose()));
        for (int a = 0; a < nrot; ++a) bvh.motion(t, col[a]) = aa[static_cast<int>(axes[a])] * rad;
      }
    }
  }
}

void bvh_forward_kinematics(const BvhFile& bvh, std::vector<Eigen::Matrix3d>& R, Eigen::MatrixX3d& P) {
  Eigen::MatrixX4d Q;
  Eigen::MatrixX3d L;
  bvh_pose(bvh, Q, L);
  forward_kinematics(bvh.parents(), Q, L, R, P);
}

Skeleton bvh_skeleton(const BvhFile& bvh) {
  Skeleton s;
  const int J = bvh.joint_count();
  s.offsets.resize(J, 3);
  for (int j = 0; j < J; ++j) {
    s.names.push_back(bvh.joints[j].name);
    s.parents.push_back(bvh.joints[j].parent);
    s.offsets.row(j) = bvh.joints[j].offset.transpose();
  }
  return s;
}

BvhFile make_bvh(const Skeleton& s, const Eigen::MatrixX4d& Q, const Eigen::MatrixX3d& root, double frame_time,
                 const std::array<Axis, 3>& axes) {
  BvhFile bvh;
  bvh.frame_time = frame_time;
  const int J = s.joint_count();
  const auto children = joint_children(s.parents);
  for (int j = 0; j < J; ++j) {
    BvhJoint jt;
    jt.name = s.names[j];
    jt.parent = s.parents[j];
    jt.offset = s.offsets.row(j).transpose();
    if (jt.parent < 0)
      jt.channels = {BvhChannel::Xposition, BvhChannel::Yposition, BvhChannel::Zposition};
    for (Axis a : axes) jt.channels.push_back(static_cast<BvhChannel>(3 + static_cast<int>(a)));
    if (children[j].empty()) {
      jt.has_end_site = true;
      jt.end_site = 0.5 * jt.offset;
      if (jt.end_site.norm() < 1e-9) jt.end_site = Eigen::Vector3d(0, 1, 0);
    }
    bvh.joints.push_back(jt);
  }
  const int T = static_cast<int>(root.rows());
  Eigen::MatrixX3d L(static_cast<Eigen::Index>(T) * J, 3);
  for (int t = 0; t < T; ++t) {
    L.middleRows(static_cast<Eigen::Index>(t) * J, J) = s.offsets;
    L.row(static_cast<Eigen::Index>(t) * J) = root.row(t);
  }
  bvh_set_pose(bvh, Q, L);
  return bvh;
}

}  // namespace geo
