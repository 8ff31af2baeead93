#include "meshret/model.h"

#include <Eigen/Geometry>
#include <cmath>

#include "geometry/skeleton.h"

namespace meshret {

namespace {
const char* kRegionNames[4] = {"body", "head", "arms", "legs"};

bool in_region(int region, geo::BodyPart part) {
  using P = geo::BodyPart;
  switch (region) {
    case 0:
      return part == P::Torso;
    case 1:
      return part == P::Head;
    case 2:
      return part == P::LeftArm || part == P::RightArm;
    default:
      return part == P::LeftLeg || part == P::RightLeg;
  }
}

nn::TransformerConfig transformer_config(const ModelConfig& c) {
  return nn::TransformerConfig{.d = c.d_model,
                               .heads = c.heads,
                               .ff = c.ff,
                               .dropout = c.dropout,
                               .activation = nn::activation_from_name(c.activation),
                               .dropout_seed = 17};
}
}  // namespace

template <typename Real>
Tensor<Real> geometry_features(const geo::Character& c, const SensorSet& s) {
  Tensor<Real> f = Tensor<Real>::zeros({s.size(), kGeometryFeatures});
  const Eigen::Vector3d hips = c.rest_joints.row(0).transpose();
  for (int i = 0; i < s.size(); ++i) {
    Real* row = f.data() + i * kGeometryFeatures;
    if (s.valid[i]) {
      for (int k = 0; k < 3; ++k) row[k] = Real((s.position(i, k) - hips[k]) / c.height);
      for (int r = 0; r < 3; ++r)
        for (int k = 0; k < 3; ++k) row[3 + r * 3 + k] = Real(s.frame[i](r, k));
    }
    row[12] = Real(s.coords[i].l);
    row[13] = Real(s.coords[i].phi / (2 * M_PI));
  }
  return f;
}

template <typename Real>
Tensor<Real> pair_features(const Tensor<Real>& d, double height) {
  AG_CHECK(d.rank() >= 1 && d.dim(-1) == 3, "pair_features: pair vectors of shape ", d.shape());
  std::vector<int64_t> dims = d.shape().dims();
  dims.back() = kPairFeatures;
  Tensor<Real> f = Tensor<Real>::empty(ag::Shape(dims));
  const Real* in = d.data();
  Real* out = f.data();
  for (int64_t q = 0; q < d.numel() / 3; ++q, in += 3, out += kPairFeatures) {
    const double norm = std::sqrt(double(in[0]) * in[0] + double(in[1]) * in[1] + double(in[2]) * in[2]);
    const double inv = norm > 0 ? 1 / norm : 0;
    for (int k = 0; k < 3; ++k) out[k] = Real(in[k] * inv);
    out[3] = Real(norm / height);
  }
  return f;
}

template <typename Real>
Tensor<Real> with_relative_root(const Tensor<Real>& q) {
  AG_CHECK(q.rank() == 4 && q.dim(2) == kJoints && q.dim(3) == 6, "with_relative_root: rotations of shape ",
           q.shape(), ", expected [B, T, 22, 6]");
  const int64_t B = q.dim(0), frames = q.dim(1), stride = kJoints * 6;
  std::vector<Real> v = q.detach().to_vector();
  for (int64_t b = 0; b < B; ++b) {
    // R_0 from the first frame's 6-D root (Gram-Schmidt of its two columns); R_0^T applied to both
    // columns of every frame's root gives R_0^T R_t once orthonormalised, since rotations commute
    // with Gram-Schmidt.
    const Real* first = v.data() + b * frames * stride;
    const Eigen::Vector3d a1(first[0], first[1], first[2]), a2(first[3], first[4], first[5]);
    const Eigen::Vector3d b1 = a1.normalized(), b2 = (a2 - b1.dot(a2) * b1).normalized();
    Eigen::Matrix3d r0;
    r0 << b1, b2, b1.cross(b2);
    for (int64_t t = 0; t < frames; ++t) {
      Real* root = v.data() + (b * frames + t) * stride;
      for (int c = 0; c < 2; ++c) {
        const Eigen::Vector3d col = r0.transpose() * Eigen::Vector3d(root[3 * c], root[3 * c + 1], root[3 * c + 2]);
        for (int k = 0; k < 3; ++k) root[3 * c + k] = Real(col[k]);
      }
    }
  }
  return Tensor<Real>::from_values(q.shape(), v);
}

int sensor_bone_place(int bone) {
  const geo::BodyPart part = geo::body_part_of_joint(bone);
  int place = 0;
  for (int j = geo::mixamo_parents()[size_t(bone)]; j >= 0; j = geo::mixamo_parents()[size_t(j)])
    place += geo::body_part_of_joint(j) == part;
  return place;
}

bool is_end_effector_bone(int joint) {
  return joint == geo::LeftHand || joint == geo::RightHand || joint == geo::LeftLeg || joint == geo::RightLeg ||
         joint == geo::Head;
}

std::vector<int64_t> end_effector_input_sensors(const std::vector<int>& sensor_bones) {
  std::vector<int64_t> out;
  for (int64_t s = 0; s < int64_t(sensor_bones.size()); ++s)
    if (is_end_effector_bone(sensor_bones[size_t(s)])) out.push_back(s);
  return out;
}

template <typename Real>
MeshRetModel<Real>::MeshRetModel(const ModelConfig& c, const std::vector<SensorCoord>& coords, ag::Rng& rng)
    : config_(c),
      coords_(coords),
      layout_(make_dmi_layout(coords, c.pairs_per_part)),
      bone_embedding_(c.as_released ? geo::kBodyParts : kJoints, c.bone_embedding, rng),
      dmi_proj_(kGroups * c.d_model, c.d_model, rng),
      geometry_proj_(4 * c.d_model, c.d_model, rng),
      motion_encoder_({kJoints * 6, c.d_model, c.d_model}, nn::Activation::relu, rng),
      encoder_(transformer_config(c), c.encoder_layers, rng),
      decoder_(transformer_config(c), c.decoder_layers, rng),
      head_(c.d_model, kJoints * 6, rng),
      position_dropout_(c.dropout) {
  c.check();
  for (const SensorCoord& sc : coords) {
    embedding_row_.push_back(c.as_released ? int64_t(geo::body_part_of_joint(sc.bone)) : int64_t(sc.bone));
    const std::vector<double> values =
        c.as_released ? std::vector<double>{sensor_bone_place(sc.bone) + sc.l, std::cos(sc.phi), std::sin(sc.phi)}
                      : std::vector<double>{sc.l, sc.phi / (2 * M_PI)};
    sensor_coordinates_.insert(sensor_coordinates_.end(), values.begin(), values.end());
  }
  // Per pair: both sensors' embeddings and coordinates.
  const int pair_features = kPairFeatures + 2 * c.bone_embedding + 2 * sensor_coordinate_width();
  // Per geometry sensor: its position and frame (the first 12 of geometry_features), its
  // coordinates and its embedding.
  const int geometry_in = kGeometryPlaceFeatures + sensor_coordinate_width() + c.bone_embedding;
  const ag::PointNetOptions norm{.unbiased_variance = c.as_released};
  this->register_module("bone_embedding", &bone_embedding_);
  for (int g = 0; g < kGroups; ++g) {
    const std::string name = "dmi." + interaction_groups()[g].name;
    const int64_t sensor_out = c.dmi_sensor_widths.back();
    // The per-sensor net runs over every pair of every frame at widths of 8 to 16: its
    // intermediates would be most of a training step's memory, and computing them again costs
    // little. The per-frame net's are few and costly to compute (widths up to 256): kept.
    dmi_sensor_.push_back(std::make_unique<nn::BlockPointNet<Real>>(
        pair_features, c.dmi_sensor_widths, sensor_out, rng,
        ag::PointNetOptions{.recompute = true, .unbiased_variance = c.as_released}));
    dmi_frame_.push_back(
        std::make_unique<nn::BlockPointNet<Real>>(sensor_out, c.dmi_frame_widths, c.d_model, rng, norm));
    this->register_module(name + ".per_sensor", dmi_sensor_.back().get());
    this->register_module(name + ".per_frame", dmi_frame_.back().get());
  }
  this->register_module("dmi.proj", &dmi_proj_);
  for (int r = 0; r < 4; ++r) {
    for (int64_t s = 0; s < int64_t(coords.size()); ++s)
      if (in_region(r, geo::body_part_of_joint(coords[s].bone))) region_sensors_[r].push_back(s);
    AG_CHECK(!region_sensors_[r].empty(), "MeshRetModel: no sensor in the ", kRegionNames[r], " region");
    geometry_.push_back(
        std::make_unique<nn::BlockPointNet<Real>>(geometry_in, c.geometry_widths, c.d_model, rng, norm));
    this->register_module(std::string("geometry.") + kRegionNames[r], geometry_.back().get());
  }
  this->register_module("geometry.proj", &geometry_proj_);
  this->register_module("motion_encoder", &motion_encoder_);
  this->register_module("encoder", &encoder_);
  this->register_module("decoder", &decoder_);
  this->register_module("head", &head_);
  if (c.as_released) this->register_module("position_dropout", &position_dropout_);
  std::vector<int> bones;
  for (const SensorCoord& sc : coords) bones.push_back(sc.bone);
  ee_sensor_count_ = int64_t(end_effector_input_sensors(bones).size());
  if (c.extra_inputs) {
    AG_CHECK(ee_sensor_count_ > 0, "MeshRetModel: no sensor on the end-effector bones for the extra inputs");
    ee_velocity_input_ = std::make_unique<nn::NormMLP<Real>>(
        std::vector<int64_t>{ee_sensor_count_ * 3, c.d_model, c.d_model}, c.dropout, rng);
    root_rotation_input_ =
        std::make_unique<nn::NormMLP<Real>>(std::vector<int64_t>{6, c.d_model, c.d_model}, c.dropout, rng);
    this->register_module("extra.ee_velocity", ee_velocity_input_.get());
    this->register_module("extra.root_rotation", root_rotation_input_.get());
  }
  if (c.head == "residual") {
    // A small head: the untrained model stays close to the Copy baseline.
    for (int64_t i = 0; i < head_.weight.numel(); ++i) head_.weight.data()[i] *= Real(0.01);
    std::fill_n(head_.bias.data(), head_.bias.numel(), Real(0));
  }
}

template <typename Real>
Tensor<Real> MeshRetModel<Real>::encode_dmi(const ModelInput<Real>& in, int64_t B, int64_t frames) {
  std::vector<Tensor<Real>> per_group;
  for (int g = 0; g < kGroups; ++g) {
    const GroupPairs& pairs = in.pairs->groups[g];
    const int64_t N = pairs.N, K = pairs.K, P = pairs.P;
    AG_CHECK(N == B * frames && in.d_source[g].shape() == ag::Shape({N, K, P, kPairFeatures}), "MeshRetModel: group ",
             interaction_groups()[g].name, " pair features of shape ", in.d_source[g].shape(), " for ", N, " frames of ",
             K, " x ", P, " pairs");
    // The pair's coordinates interleaved: (c_i[0], c_j[0], c_i[1], c_j[1], ..).
    const int C = sensor_coordinate_width();
    std::vector<int64_t> row_i(N * K * P), row_j(N * K * P);
    std::vector<Real> pair_coords(N * K * P * 2 * C);
    for (int64_t q = 0; q < N * K * P; ++q) {
      const int64_t i = pairs.i[q], j = pairs.j[q];
      row_i[q] = embedding_row_[size_t(i)], row_j[q] = embedding_row_[size_t(j)];
      for (int k = 0; k < C; ++k) {
        pair_coords[(q * C + k) * 2] = Real(sensor_coordinates_[size_t(i * C + k)]);
        pair_coords[(q * C + k) * 2 + 1] = Real(sensor_coordinates_[size_t(j * C + k)]);
      }
    }
    const ag::Shape pair_shape{N, K, P};
    // The pair tokens [N, K, P, features]: written once (the embeddings' rows looked up in place),
    // the same values and gradients as concatenating the looked-up embeddings.
    const ag::Index lookup_i(std::move(row_i)), lookup_j(std::move(row_j));
    const Tensor<Real> features = ag::concat_rows<Real>({{in.d_source[g]},
                                                         {bone_embedding_.weight, &lookup_i},
                                                         {bone_embedding_.weight, &lookup_j},
                                                         {Tensor<Real>::from_values({N, K, P, 2 * C}, pair_coords)}},
                                                        pair_shape);
    const ag::Mask pair_valid(pair_shape, pairs.valid);
    std::vector<uint8_t> observer_valid(N * K, 0);
    for (int64_t q = 0; q < N * K * P; ++q) observer_valid[q / P] |= pairs.valid[q];
    const ag::Mask frame_valid(ag::Shape{N, K}, observer_valid);
    const Tensor<Real> per_sensor = dmi_sensor_[g]->forward(features, &pair_valid);  // [N, K, ws]
    per_group.push_back(dmi_frame_[g]->forward(per_sensor, &frame_valid));           // [N, wf]
  }
  return ag::reshape(dmi_proj_.forward(ag::concat(per_group, -1)), {B, frames, config_.d_model});
}

template <typename Real>
Tensor<Real> MeshRetModel<Real>::encode_geometry(const Tensor<Real>& features, const ag::Mask& valid) {
  const int64_t B = features.dim(0), S = features.dim(1);
  AG_CHECK(S == int64_t(coords_.size()) && valid.shape == ag::Shape({B, S}), "MeshRetModel: geometry features ",
           features.shape(), " and mask ", valid.shape, " for ", coords_.size(), " sensors");
  std::vector<Tensor<Real>> pooled;
  for (int r = 0; r < 4; ++r) {
    const std::vector<int64_t>& idx = region_sensors_[r];
    const int64_t Sr = int64_t(idx.size());
    const int C = sensor_coordinate_width();
    std::vector<int64_t> rows(B * Sr);
    std::vector<uint8_t> mask(B * Sr);
    std::vector<Real> sensor_coords(B * Sr * C);
    for (int64_t b = 0; b < B; ++b)
      for (int64_t k = 0; k < Sr; ++k) {
        rows[b * Sr + k] = embedding_row_[size_t(idx[k])];
        mask[b * Sr + k] = valid.values[b * S + idx[k]];
        for (int c = 0; c < C; ++c) sensor_coords[(b * Sr + k) * C + c] = Real(sensor_coordinates_[size_t(idx[k] * C + c)]);
      }
    // geometry_features' last two columns are (l, phi / 2 pi), the coordinates without
    // as_released; with it the place features are followed by the released ones.
    const Tensor<Real> selected = ag::index_select(features, 1, ag::Index(idx));
    const Tensor<Real> located =
        config_.as_released
            ? ag::concat<Real>({ag::slice(selected, 2, 0, kGeometryPlaceFeatures), Tensor<Real>::from_values({B, Sr, C}, sensor_coords)}, -1)
            : selected;
    const Tensor<Real> x =
        ag::concat<Real>({located, bone_embedding_.forward(ag::Index(ag::Shape{B, Sr}, rows))}, -1);
    const ag::Mask m(ag::Shape{B, Sr}, mask);
    pooled.push_back(geometry_[r]->forward(x, &m));
  }
  return ag::reshape(geometry_proj_.forward(ag::concat(pooled, -1)), {B, 1, config_.d_model});
}

template <typename Real>
Tensor<Real> MeshRetModel<Real>::forward(const ModelInput<Real>& in) {
  AG_CHECK(in.pairs, "MeshRetModel: no DMI pairs given");
  AG_CHECK(in.q_source.rank() == 4 && in.q_source.dim(2) == kJoints && in.q_source.dim(3) == 6,
           "MeshRetModel: source rotations of shape ", in.q_source.shape(), ", expected [B, T, 22, 6]");
  const int64_t B = in.q_source.dim(0), frames = in.q_source.dim(1), d = config_.d_model;
  const Tensor<Real> positions = nn::sinusoidal_encoding<Real>(frames + 1, d);
  const Tensor<Real> q_relative = with_relative_root(in.q_source);
  // Encoder: the target's geometry token, then the source's interaction field frame by frame.
  Tensor<Real> frame_tokens = encode_dmi(in, B, frames);
  if (config_.extra_inputs) {
    const int64_t E = ee_sensor_count_;
    AG_CHECK(in.ee_velocity_source.shape() == ag::Shape({B, frames, E, 3}),
             "MeshRetModel: end-effector velocities of shape ", in.ee_velocity_source.shape(), ", expected [", B, ", ",
             frames, ", ", E, ", 3]");
    frame_tokens = ag::add(frame_tokens, ee_velocity_input_->forward(ag::reshape(in.ee_velocity_source, {B, frames, E * 3})));
    frame_tokens = ag::add(frame_tokens,
                           root_rotation_input_->forward(ag::reshape(ag::slice(q_relative, 2, 0, 1), {B, frames, 6})));
  }
  // The released code drops out after adding the positions (one module, two draws).
  const auto positioned = [&](const Tensor<Real>& tokens) {
    const Tensor<Real> x = ag::add(tokens, positions);
    return config_.as_released ? position_dropout_.forward(x) : x;
  };
  const Tensor<Real> enc_in =
      positioned(ag::concat<Real>({encode_geometry(in.geometry_target, in.valid_target), frame_tokens}, 1));
  // Decoder: the source's geometry token, then its motion frame by frame.
  const Tensor<Real> motion = motion_encoder_.forward(ag::reshape(q_relative, {B, frames, kJoints * 6}));
  const Tensor<Real> dec_in = positioned(ag::concat<Real>({encode_geometry(in.geometry_source, in.valid_source), motion}, 1));
  const Tensor<Real> memory = encoder_.forward(enc_in);
  const ag::Mask align =
      config_.as_released ? nn::released_alignment_mask(frames + 1) : nn::alignment_mask(frames + 1, 1);
  const Tensor<Real> out = decoder_.forward(dec_in, memory, {}, {.attn_mask = &align});
  Tensor<Real> q = ag::reshape(head_.forward(ag::slice(out, 1, 1, frames + 1)), {B, frames, kJoints, 6});
  if (config_.head == "residual") q = ag::add(in.q_source, q);
  return ag::concat<Real>({ag::slice(in.q_source, 2, 0, 1), ag::slice(q, 2, 1, kJoints)}, 2);  // the source's root
}

template Tensor<float> pair_features(const Tensor<float>&, double);
template Tensor<double> pair_features(const Tensor<double>&, double);
template Tensor<float> with_relative_root(const Tensor<float>&);
template Tensor<double> with_relative_root(const Tensor<double>&);
template Tensor<float> geometry_features<float>(const geo::Character&, const SensorSet&);
template Tensor<double> geometry_features<double>(const geo::Character&, const SensorSet&);
template class MeshRetModel<float>;
template class MeshRetModel<double>;

}  // namespace meshret
