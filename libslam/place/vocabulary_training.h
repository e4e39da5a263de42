#pragma once
// Training a vocabulary tree from descriptors (Gálvez-López & Tardós 2012, section IV): the
// descriptors are split into k clusters by k-medians, each cluster again, L levels deep.
// - Seeding: k-means++ (Arthur & Vassilvitskii 2007): the first centre uniformly, each next one with
//   probability proportional to the squared Hamming distance to the nearest chosen centre.
// - Iteration: assign every descriptor to its nearest centre (the first on a tie), then set each
//   centre to the bitwise majority of its descriptors (a bit is 1 when more than half of them have
//   it: the binary median), until no assignment changes or max_iterations.
// - A node whose descriptors are at most k distinct values gets one child per value; a cluster of a
//   single distinct descriptor, or at depth L, is a word.
// - Weights: IDF ln(N / n_i) over the N training images (with at least one descriptor), n_i of which
//   have a descriptor whose lookup ends in word i; a word no image reaches by lookup counts as
//   seen once. TF and binary weighting give every word 1.
// Node ids are assigned level by level (children of a node are consecutive), and each node's
// clustering draws from its own generator seeded from (seed, node id), so the result depends on the
// seed and the descriptors only, not on the number of threads.
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "place/vocabulary.h"

namespace sp {

struct VocabularyTrainingOptions {
  int branching = 10;  // k (ORBvoc.txt: 10)
  int levels = 6;      // L (ORBvoc.txt: 6, up to 10^6 words)
  Weighting weighting = Weighting::TfIdf;
  std::uint64_t seed = 1;
  int max_iterations = 30;  // k-medians rounds per node at most (most nodes settle in fewer)
  int threads = 0;          // 0: one per hardware thread
};

// images: one CV_8UC1 matrix of 32-byte descriptors per training image (the IDF's documents).
// Throws sp::Error when there are no descriptors or an option is out of range.
Vocabulary train_vocabulary(const std::vector<cv::Mat>& images, const VocabularyTrainingOptions& options);

}  // namespace sp
