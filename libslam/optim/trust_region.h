#pragma once
// What our own Levenberg-Marquardt solvers (the pose solver, optim/pose_optimizer.cpp; the
// windowed bundle adjustment, optim/schur_ba.cpp) share with Ceres, the solver they replace for
// small problems: its trust-region schedule and tolerances, and Huber's loss as Ceres applies it.
// The step solves (H + D / radius) delta = -g with D = diag(H) clamped; a step is taken when it
// achieves at least a small share of the decrease its quadratic model predicts, and the radius
// grows or shrinks with that share.
#include <algorithm>
#include <cmath>

namespace sp {

struct TrustRegion {
  static constexpr double kInitialRadius = 1e4;
  static constexpr double kMinRelativeDecrease = 1e-3;
  static constexpr double kMinDiagonal = 1e-6, kMaxDiagonal = 1e32;
  static constexpr double kFunctionTolerance = 1e-6;
  static constexpr double kGradientTolerance = 1e-10;
  static constexpr double kParameterTolerance = 1e-8;
};

// The radius and how it changes after a rejected and an accepted step (Ceres's
// LevenbergMarquardtStrategy).
class TrustRegionRadius {
 public:
  double radius() const { return radius_; }
  void reject() {
    radius_ /= decrease_factor_;
    decrease_factor_ *= 2.0;
  }
  // relative: the achieved decrease over the predicted one.
  void accept(double relative) {
    radius_ = radius_ / std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * relative - 1.0, 3));
    decrease_factor_ = 2.0;
  }

 private:
  double radius_ = TrustRegion::kInitialRadius;
  double decrease_factor_ = 2.0;
};

// Huber's rho of a squared residual s with threshold delta^2 (Ceres's HuberLoss), and its
// derivative, the weight of the residual in the normal equations (iteratively reweighted; for
// Huber's loss Ceres's corrected residuals and Jacobians reduce to the same weighting).
struct Robust {
  double rho = 0.0;
  double weight = 1.0;
};

inline Robust huber(double s, double delta_squared) {
  if (delta_squared <= 0.0 || s <= delta_squared) return {s, 1.0};
  const double root = std::sqrt(s);
  const double delta = std::sqrt(delta_squared);
  return {2.0 * delta * root - delta_squared, delta / root};
}

}  // namespace sp
