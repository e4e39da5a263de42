#pragma once
// BoW-guided matching (ORB-SLAM's SearchByBoW, written from its description): two feature sets are
// compared only where their features fall under the same vocabulary node (the direct index), so a
// keyframe-to-frame match costs a fraction of brute force and needs no pose guess.
#include <opencv2/core.hpp>
#include <vector>

#include "feature/matcher.h"
#include "place/bow_vector.h"

namespace sp {

struct BowMatchOptions {
  int max_distance = kStrictDistance;  // Hamming distance of an accepted match at most
  double ratio = 0.75;                 // best < ratio * second best within the node
  bool check_rotation = true;          // keep the dominant keypoint rotations (filter_by_rotation)
};

// query: the features that may be matched (e.g. a keyframe's features with map points: `usable`);
// train: the other image's. Each train feature is used once (the closer query wins). Match.query
// and Match.train index the two descriptor matrices; `query_keypoints` / `train_keypoints` give
// the angles for the rotation check.
std::vector<Match> match_by_words(const cv::Mat& query_descriptors, const FeatureVector& query_words,
                                  const std::vector<cv::KeyPoint>& query_keypoints, const std::vector<bool>& usable,
                                  const cv::Mat& train_descriptors, const FeatureVector& train_words,
                                  const std::vector<cv::KeyPoint>& train_keypoints,
                                  const BowMatchOptions& options = {});

}  // namespace sp
