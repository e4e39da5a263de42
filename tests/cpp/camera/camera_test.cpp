#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "camera/depth_model.h"
#include "camera/pinhole.h"
#include "camera/stereo_rig.h"
#include "core/error.h"

namespace sp {
namespace {

PinholeOptions tum_fr1() {
  PinholeOptions k;
  k.fx = 517.306408;
  k.fy = 516.469215;
  k.cx = 318.643040;
  k.cy = 255.313989;
  k.k1 = 0.262383;
  k.k2 = -0.953104;
  k.p1 = -0.005358;
  k.p2 = 0.002628;
  k.k3 = 1.163314;
  return k;
}

PinholeOptions euroc_cam0() {
  PinholeOptions k;
  k.fx = 458.654;
  k.fy = 457.296;
  k.cx = 367.215;
  k.cy = 248.375;
  k.k1 = -0.28340811;
  k.k2 = 0.07395907;
  k.p1 = 0.00019359;
  k.p2 = 1.76187114e-05;
  return k;
}

TEST(Pinhole, ProjectUnprojectRoundTrip) {
  const PinholeCamera camera(tum_fr1(), 640, 480);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> xy(-1.0, 1.0), z(0.3, 8.0);
  int checked = 0;
  for (int i = 0; i < 1000; ++i) {
    const Eigen::Vector3d p(0.8 * xy(rng), 0.6 * xy(rng), 1.0);  // normalised coordinates
    const Eigen::Vector3d scaled = p * z(rng);
    // The distortion polynomial is only invertible over the field of view: test points in the image.
    if (!camera.in_image(camera.project_undistorted(p)) || !camera.in_image(camera.project(p))) continue;
    ++checked;
    const Eigen::Vector3d back = camera.unproject(camera.project(scaled), scaled.z());
    EXPECT_LT((back - scaled).norm(), 1e-9 * scaled.z()) << scaled.transpose();
    const Eigen::Vector3d ideal = camera.unproject_undistorted(camera.project_undistorted(scaled), scaled.z());
    EXPECT_LT((ideal - scaled).norm(), 1e-12);
  }
  EXPECT_GT(checked, 100);
}

// Distortion round trip to < 1e-6 px over every 4th pixel of the image, for two real calibrations.
TEST(Pinhole, DistortionRoundTripBelowMicroPixelOverTheImage) {
  for (const auto& [intrinsics, width, height] :
       {std::tuple{tum_fr1(), 640, 480}, std::tuple{euroc_cam0(), 752, 480}}) {
    const PinholeCamera camera(intrinsics, width, height);
    double worst = 0.0;
    for (int v = 0; v < height; v += 4) {
      for (int u = 0; u < width; u += 4) {
        const Eigen::Vector2d raw(u, v);
        const Eigen::Vector3d ray = camera.unproject(raw, 1.0);
        worst = std::max(worst, (camera.project(ray) - raw).norm());
      }
    }
    EXPECT_LT(worst, 1e-6);
  }
}

TEST(Pinhole, UndistortPointAgreesWithOpenCv) {
  const PinholeOptions k = tum_fr1();
  const PinholeCamera camera(k, 640, 480);
  const cv::Mat K = (cv::Mat_<double>(3, 3) << k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
  const cv::Mat D = (cv::Mat_<double>(1, 5) << k.k1, k.k2, k.p1, k.p2, k.k3);
  std::vector<cv::Point2d> raw{{10, 10}, {320, 240}, {630, 470}, {100, 400}}, ours, theirs;
  cv::undistortPoints(raw, theirs, K, D, cv::noArray(), K,
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-12));
  for (std::size_t i = 0; i < raw.size(); ++i) {
    const Eigen::Vector2d u = camera.undistort_point({raw[i].x, raw[i].y});
    EXPECT_NEAR(u.x(), theirs[i].x, 1e-3);
    EXPECT_NEAR(u.y(), theirs[i].y, 1e-3);
  }
}

TEST(DepthModel, MetresValidityAndVirtualRight) {
  CameraOptions camera;
  camera.left.fx = 500.0;
  camera.depth_factor = 5000.0;
  camera.virtual_baseline = 0.08;
  camera.depth_near = 0.1;
  camera.depth_far = 8.0;
  const DepthModel model = DepthModel::from_rgbd(camera);
  EXPECT_DOUBLE_EQ(model.metres(10000), 2.0);
  EXPECT_DOUBLE_EQ(model.metres(0), 0.0);
  EXPECT_FALSE(model.valid(0.0));
  EXPECT_FALSE(model.valid(9.0));
  EXPECT_TRUE(model.valid(2.0));
  EXPECT_DOUBLE_EQ(model.bf(), 40.0);
  EXPECT_DOUBLE_EQ(model.virtual_right(300.0, 2.0), 280.0);
}

CameraOptions raw_euroc_pair() {
  CameraOptions camera;
  camera.type = SensorType::Stereo;
  camera.width = 752;
  camera.height = 480;
  camera.left = euroc_cam0();
  PinholeOptions right;
  right.fx = 457.587;
  right.fy = 456.134;
  right.cx = 379.999;
  right.cy = 255.238;
  right.k1 = -0.28368365;
  right.k2 = 0.07451284;
  right.p1 = -0.00010473;
  right.p2 = -3.55590700e-05;
  camera.right = right;
  camera.rectified = false;
  camera.right_from_left = {0.999997256478,
                            0.002312067192,
                            0.000376008102,
                            -0.110073808127,
                            -0.002317135723,
                            0.999898048507,
                            0.014089835847,
                            0.000399121547,
                            -0.000343393121,
                            -0.014090668453,
                            0.999900662638,
                            -0.000853702503,
                            0,
                            0,
                            0,
                            1};
  return camera;
}

// A synthetic raw pair: 3D points projected through each camera's own distortion. After
// rectification, corresponding points share a row, and disparity gives back the depth.
TEST(StereoRig, RectificationPutsCorrespondencesOnTheSameRow) {
  const CameraOptions camera = raw_euroc_pair();
  const StereoRig rig(camera);
  ASSERT_TRUE(rig.needs_rectification());
  EXPECT_NEAR(rig.baseline(), 0.1101, 1e-3);
  const PinholeCamera left(camera.left, camera.width, camera.height);
  const PinholeCamera right(*camera.right, camera.width, camera.height);
  const SE3 T_rl = se3_from_row_major(camera.right_from_left);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> xy(-0.6, 0.6), z(1.0, 10.0);
  int used = 0;
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d p_l(xy(rng), 0.6 * xy(rng), z(rng));
    const Eigen::Vector3d p_r = T_rl * p_l;
    const Eigen::Vector2d raw_l = left.project(p_l), raw_r = right.project(p_r);
    if (!left.in_image(raw_l) || !right.in_image(raw_r)) continue;
    const Eigen::Vector2d rect_l = rig.rectify_left_point(raw_l), rect_r = rig.rectify_right_point(raw_r);
    EXPECT_LT(std::abs(rect_l.y() - rect_r.y()), 0.1);
    const Eigen::Vector3d p_rect = rig.rectified_from_raw_left() * p_l;
    const double disparity = rect_l.x() - rect_r.x();
    EXPECT_NEAR(rig.bf() / disparity, p_rect.z(), 1e-6 * p_rect.z());
    ++used;
  }
  EXPECT_GT(used, 500);
}

// The remap tables agree with the point mapping: the raw pixel a rectified pixel samples from maps
// back onto that rectified pixel.
TEST(StereoRig, RemapTablesMatchPointRectification) {
  const CameraOptions camera = raw_euroc_pair();
  const StereoRig rig(camera);
  cv::Mat raw_left(camera.height, camera.width, CV_32FC2), raw_right;
  // Encode each raw pixel's own coordinates, remap them, and read back where each rectified pixel came from.
  for (int v = 0; v < camera.height; ++v) {
    for (int u = 0; u < camera.width; ++u) raw_left.at<cv::Vec2f>(v, u) = cv::Vec2f(u, v);
  }
  raw_right = raw_left.clone();
  cv::Mat rect_left, rect_right;
  rig.rectify(raw_left, raw_right, rect_left, rect_right);
  double worst = 0.0;
  for (int v = 40; v < camera.height - 40; v += 20) {
    for (int u = 40; u < camera.width - 40; u += 20) {
      const cv::Vec2f source = rect_left.at<cv::Vec2f>(v, u);
      const Eigen::Vector2d back = rig.rectify_left_point({source[0], source[1]});
      worst = std::max(worst, (back - Eigen::Vector2d(u, v)).norm());
    }
  }
  EXPECT_LT(worst, 0.05);
}

TEST(StereoRig, RectifiedPairPassesThroughAndBadGeometryIsRejected) {
  CameraOptions camera;
  camera.type = SensorType::Stereo;
  camera.width = 540;
  camera.height = 540;
  camera.left.fx = camera.left.fy = 477.225;
  camera.left.cx = camera.left.cy = 270.5;
  camera.baseline = 0.07;
  const StereoRig rig(camera);
  EXPECT_FALSE(rig.needs_rectification());
  EXPECT_DOUBLE_EQ(rig.bf(), 477.225 * 0.07);
  EXPECT_EQ(rig.rectify_left_point({12.5, 30.25}), Eigen::Vector2d(12.5, 30.25));

  CameraOptions swapped = raw_euroc_pair();
  swapped.right_from_left[3] = 0.110073808127;  // right camera to the left
  EXPECT_THROW(StereoRig{swapped}, ConfigError);
  CameraOptions rgbd;
  EXPECT_THROW(StereoRig{rgbd}, ConfigError);
}

}  // namespace
}  // namespace sp
