#pragma once
// Pose-graph optimisation over keyframe poses (the essential graph of a loop correction,
// loop/loop_closer.h).
//
// Nodes are camera-from-world poses T_iw; an edge (i, j) holds a measured relative pose
// T_ij = T_iw T_jw^-1. The residual of an edge is, with the estimate T_ij' = T_iw T_jw^-1,
//   r = w * [ t_ij' - t_ij ;  2 vec(q_ij^-1 q_ij') ]
// (translation in metres, rotation as twice the quaternion's vector part, ~radians for small
// errors), the parameterisation of Ceres' own pose_graph_3d example: each pose is a translation
// block and an Eigen quaternion block on ceres::EigenQuaternionManifold, and the residual is
// automatically differentiated. Fixed nodes anchor the gauge. SE(3) edges: RGB-D and stereo know
// their scale; Sim(3) edges (monocular) would add a scale per node.
#include <vector>

#include "core/se3.h"

namespace sp {

struct PoseGraphEdge {
  std::size_t i = 0, j = 0;
  SE3 T_ij = SE3::Identity();  // measured T_iw * T_jw^-1
  double weight = 1.0;
};

struct PoseGraphOptions {
  int iterations = 20;  // Levenberg-Marquardt iterations at most (ORB-SLAM: 20)
};

struct PoseGraphResult {
  std::vector<SE3> poses;  // T_iw per node
  double initial_cost = 0.0;
  double final_cost = 0.0;
  int iterations = 0;
};

// poses: initial T_iw; fixed: per node, held constant (at least one should be). Edges to unknown
// nodes are an error (sp::Error).
PoseGraphResult optimise_pose_graph(const std::vector<SE3>& poses, const std::vector<bool>& fixed,
                                    const std::vector<PoseGraphEdge>& edges, const PoseGraphOptions& options = {});

// The same relative pose measured from two poses: T_iw * T_jw^-1.
inline SE3 relative_pose(const SE3& T_iw, const SE3& T_jw) { return T_iw * T_jw.inverse(); }

}  // namespace sp
