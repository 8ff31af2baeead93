// Skinning weights derived from distances to the bones, for meshes that come without any.
//
// Legend: V vertices, J = 22 joints.   V0  V x 3 rest vertices,  P0  J x 3 rest joint positions
//
// Every joint owns a bone segment: from the joint to its main child (Spine2 -> Neck, Hips ->
// Spine), for leaves (Head, hands, toe bases) continuing the parent->joint direction over half
// the parent bone's length. A vertex is weighted to its `nearest` closest bones with
// w_j ~ 1 / (d_j + eps)^power, normalised (eps = 1e-3 of the skeleton's height). This is a
// plain approximation (no visibility or heat diffusion): good enough to pose a mesh for tests and
// sensors, not a substitute for an artist's skin.
#pragma once

#include <Eigen/Core>

namespace geo {

struct BoneWeightOptions {
  int nearest = 3;
  double power = 4.0;
};

Eigen::MatrixXd bone_distance_weights(const Eigen::MatrixX3d& V0, const Eigen::MatrixX3d& P0,
                                      const BoneWeightOptions& options = {});

}  // namespace geo
