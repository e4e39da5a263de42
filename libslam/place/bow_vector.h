#pragma once
// What a vocabulary makes of one image's descriptors (Gálvez-López & Tardós 2012):
// - BowVector: the image's words with their weights (TF-IDF or another weighting), L1-normalised,
//   sorted by word id. Two images are compared by score_l1.
// - FeatureVector: for each vocabulary node at a chosen level, the indices of the image's features
//   whose word lies below it (the "direct index"), sorted by node id. BoW-guided matching compares only
//   features that share such a node.
// Sorted vectors instead of maps: one allocation per image, and merging two of them (scoring,
// matching) walks both in order.
#include <cstdint>
#include <utility>
#include <vector>

namespace sp {

using WordId = std::uint32_t;
using NodeId = std::uint32_t;

struct BowVector {
  std::vector<std::pair<WordId, double>> words;  // sorted by word id, each id once
  bool empty() const { return words.empty(); }
  std::size_t size() const { return words.size(); }
};

struct FeatureVector {
  std::vector<std::pair<NodeId, std::vector<std::uint32_t>>> nodes;  // sorted by node id; features ascending
  bool empty() const { return nodes.empty(); }
};

// L1 score of two L1-normalised vectors: 1 - |a - b|_1 / 2, in [0, 1] (1: same words, same weights).
// Computed over the common words only, as sum(|a_i| + |b_i| - |a_i - b_i|) / 2, which is the same
// value for normalised vectors and the form DBoW2 uses, so scores agree with it to rounding.
double score_l1(const BowVector& a, const BowVector& b);

// Divides every weight by the sum of |weights| (nothing to do for an empty or all-zero vector).
void normalise_l1(BowVector& v);

}  // namespace sp
