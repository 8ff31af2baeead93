#include "meshret/dmi.h"

#include <algorithm>
#include <numeric>

namespace meshret {

const std::array<InteractionGroup, kGroups>& interaction_groups() {
  using P = geo::BodyPart;
  using J = geo::MixamoJoint;
  static const std::array<InteractionGroup, kGroups> groups{{
      {"left_arm_head", {J::LeftArm, J::LeftForeArm, J::LeftHand}, {P::Head}, P::LeftArm},
      {"right_arm_head", {J::RightArm, J::RightForeArm, J::RightHand}, {P::Head}, P::RightArm},
      {"left_forearm", {J::LeftForeArm, J::LeftHand}, {P::RightArm, P::Torso}, P::LeftArm},
      {"right_forearm", {J::RightForeArm, J::RightHand}, {P::LeftArm, P::Torso}, P::RightArm},
      {"left_shin", {J::LeftLeg}, {P::RightLeg, P::Torso}, P::LeftLeg},
      {"right_shin", {J::RightLeg}, {P::LeftLeg, P::Torso}, P::RightLeg},
  }};
  return groups;
}

DmiLayout make_dmi_layout(const std::vector<SensorCoord>& coords, int L) {
  AG_CHECK(L >= 2 && L % 2 == 0, "DMI: L must be even and at least 2, got ", L);
  DmiLayout layout;
  layout.L = L;
  for (int g = 0; g < kGroups; ++g) {
    const InteractionGroup& group = interaction_groups()[g];
    for (int64_t s = 0; s < int64_t(coords.size()); ++s)
      if (std::find(group.observers.begin(), group.observers.end(), coords[s].bone) != group.observers.end())
        layout.observers[g].push_back(s);
    for (geo::BodyPart part : group.targets) {
      std::vector<int64_t> set;
      for (int64_t s = 0; s < int64_t(coords.size()); ++s)
        if (geo::body_part_of_joint(coords[s].bone) == part) set.push_back(s);
      layout.target_sets[g].push_back(set);
    }
    AG_CHECK(!layout.observers[g].empty(), "DMI: no sensor observes for group ", group.name);
  }
  return layout;
}

int64_t DmiPairs::valid_count() const {
  int64_t n = 0;
  for (const GroupPairs& g : groups) n += std::count(g.valid.begin(), g.valid.end(), uint8_t(1));
  return n;
}

template <typename Real>
DmiPairs select_pairs(const Tensor<Real>& p, const std::vector<uint8_t>& valid, const DmiLayout& layout) {
  AG_CHECK(p.rank() == 3 && p.dim(2) == 3 && p.dim(1) == int64_t(valid.size()), "select_pairs: positions of shape ",
           p.shape(), " for ", valid.size(), " sensors");
  const int64_t N = p.dim(0), S = p.dim(1), half = layout.L / 2;
  DmiPairs out;
  for (int g = 0; g < kGroups; ++g) {
    GroupPairs& gp = out.groups[g];
    gp.N = N, gp.K = int64_t(layout.observers[g].size()), gp.P = layout.pairs_per_observer(g);
    gp.i.assign(N * gp.K * gp.P, 0);
    gp.j.assign(N * gp.K * gp.P, 0);
    gp.valid.assign(N * gp.K * gp.P, 0);
    // Frames are independent: in parallel, each writing its own rows, so the result does not
    // depend on the thread count.
#pragma omp parallel
    {
      std::vector<std::pair<Real, int64_t>> by_distance;
#pragma omp for schedule(static)
      for (int64_t n = 0; n < N; ++n)
        for (int64_t k = 0; k < gp.K; ++k) {
          const int64_t obs = layout.observers[g][k];
          const Real* pi = p.data() + (n * S + obs) * 3;
          int64_t at = (n * gp.K + k) * gp.P;
          for (const std::vector<int64_t>& set : layout.target_sets[g]) {
            // Valid targets of this part by distance in this frame: the nearest and furthest
            // halves. Only those are put in order ((distance, index) is a total order, so this
            // picks what sorting the whole set would).
            by_distance.clear();
            if (valid[obs])
              for (int64_t s : set)
                if (valid[s]) {
                  const Real* pj = p.data() + (n * S + s) * 3;
                  const Real dx = pj[0] - pi[0], dy = pj[1] - pi[1], dz = pj[2] - pi[2];
                  by_distance.push_back({dx * dx + dy * dy + dz * dz, s});
                }
            const int64_t count = int64_t(by_distance.size());
            const int64_t nearest = std::min(half, count), furthest = std::min(half, count - nearest);
            const auto begin = by_distance.begin(), end = by_distance.end();
            std::partial_sort(begin, begin + nearest, end);
            std::nth_element(begin + nearest, end - furthest, end);
            std::sort(end - furthest, end);
            for (int64_t q = 0; q < layout.L; ++q, ++at) {
              gp.i[at] = obs;
              gp.j[at] = obs;  // padding: the observer itself
              if (q < nearest)
                gp.j[at] = by_distance[q].second;
              else if (q < nearest + furthest)
                gp.j[at] = by_distance[count - 1 - (q - nearest)].second;
              gp.valid[at] = q < nearest + furthest;
            }
          }
        }
    }
  }
  return out;
}

DmiPairs restrict_to_target(const DmiPairs& source, const std::vector<uint8_t>& valid_target) {
  DmiPairs out = source;
  for (GroupPairs& g : out.groups)
    for (size_t q = 0; q < g.valid.size(); ++q) {
      AG_CHECK(g.i[q] < int64_t(valid_target.size()) && g.j[q] < int64_t(valid_target.size()),
               "restrict_to_target: the target has ", valid_target.size(), " sensors, fewer than the source");
      g.valid[q] = g.valid[q] && valid_target[g.i[q]] && valid_target[g.j[q]];
    }
  return out;
}

template <typename Real>
Tensor<Real> pair_vectors(const PosedSensors<Real>& posed, const GroupPairs& pairs) {
  const int64_t N = posed.p.dim(0), S = posed.p.dim(1);
  AG_CHECK(N == pairs.N, "pair_vectors: ", N, " posed frames for pairs selected on ", pairs.N);
  std::vector<int64_t> fi(pairs.i.size()), fj(pairs.j.size());
  const int64_t per_frame = pairs.K * pairs.P;
  for (size_t q = 0; q < fi.size(); ++q) {
    const int64_t n = int64_t(q) / per_frame;
    fi[q] = n * S + pairs.i[q];
    fj[q] = n * S + pairs.j[q];
  }
  return ag::reshape(pair_vectors_at(posed, fi, fj), {N, pairs.K, pairs.P, 3});
}

template <typename Real>
Tensor<Real> pair_vectors_at(const PosedSensors<Real>& posed, const std::vector<int64_t>& fi,
                             const std::vector<int64_t>& fj) {
  const int64_t NS = posed.p.dim(0) * posed.p.dim(1);
  return ag::relative_in_frame(ag::reshape(posed.t, {NS, 3, 3}), ag::reshape(posed.p, {NS, 3}), ag::Index(fi),
                               ag::Index(fj));
}

template DmiPairs select_pairs(const Tensor<float>&, const std::vector<uint8_t>&, const DmiLayout&);
template DmiPairs select_pairs(const Tensor<double>&, const std::vector<uint8_t>&, const DmiLayout&);
template Tensor<float> pair_vectors(const PosedSensors<float>&, const GroupPairs&);
template Tensor<double> pair_vectors(const PosedSensors<double>&, const GroupPairs&);
template Tensor<float> pair_vectors_at(const PosedSensors<float>&, const std::vector<int64_t>&,
                                       const std::vector<int64_t>&);
template Tensor<double> pair_vectors_at(const PosedSensors<double>&, const std::vector<int64_t>&,
                                        const std::vector<int64_t>&);

}  // namespace meshret
