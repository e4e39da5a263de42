stillpoint_add_library(optim
  SOURCES se3_manifold.cpp reprojection.cpp pose_optimizer.cpp pose_prior.cpp triangulation.cpp bundle_adjustment.cpp schur_ba.cpp
  PUBLIC_DEPS stillpoint::core Ceres::ceres)
