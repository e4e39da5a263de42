#pragma once
// A bag-of-binary-words vocabulary tree for 256-bit ORB descriptors, the scheme of Gálvez-López &
// Tardós, "Bags of Binary Words for Fast Place Recognition in Image Sequences" (T-RO 2012), which
// DBoW2 and ORB-SLAM use. Written from the paper; see vocabulary_training.h for how a tree is built
// and vocabulary_io.h for the file formats (DBoW2's text format, i.e. ORBvoc.txt, and our binary one).
//
// The tree: a root, and below every inner node at most k children (branching factor k), at most L
// levels below the root. Each node holds a descriptor (a cluster centre); the leaves are the words.
// A descriptor's word is found by descending from the root to the child with the smallest Hamming
// distance (the first such child on a tie, children in node-id order) until a leaf. Word ids number
// the leaves in node-id order: 0, 1, 2, ...
//
// Weights: each word has a weight fixed at training (IDF: ln(N / n_i) with N training images and n_i
// of them holding word i; 1 for TF and binary weighting). An image's BowVector sums, per word, the
// weight of each of its features (TF-IDF, TF) or takes it once (IDF, binary), then is L1-normalised.
// Scoring is L1 (bow_vector.h).
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "place/binary_descriptor.h"
#include "place/bow_vector.h"

namespace sp {

// The numbers are DBoW2's enum values, as they appear in ORBvoc.txt's header.
enum class Weighting : int { TfIdf = 0, Tf = 1, Idf = 2, Binary = 3 };
enum class Scoring : int { L1 = 0 };

const char* weighting_name(Weighting weighting);  // "tf-idf", "tf", "idf", "binary"
const char* scoring_name(Scoring scoring);        // "l1"

struct VocabularyNode {
  NodeId parent = 0;  // the root (node 0) is its own parent
  bool leaf = false;
  PackedDescriptor descriptor{};  // the cluster centre (zero for the root)
  double weight = 0.0;            // words: the word's weight; inner nodes: 0
};

// One descriptor's place in the tree.
struct WordLookup {
  WordId word = 0;
  double weight = 0.0;
  NodeId node = 0;           // the leaf's node id
  NodeId node_at_level = 0;  // the ancestor at depth L - levels_up (or the leaf if that is shallower)
};

class Vocabulary {
 public:
  static constexpr int kMaxBranching = 1000;
  static constexpr int kMaxLevels = 16;

  // nodes[0] is the root; every other node's parent has a smaller id and is not a leaf. Throws
  // sp::Error naming the first node that breaks the shape (k, L, parents, leaves).
  Vocabulary(int branching, int levels, Weighting weighting, Scoring scoring, std::vector<VocabularyNode> nodes);

  int branching() const { return branching_; }
  int levels() const { return levels_; }
  Weighting weighting() const { return weighting_; }
  Scoring scoring() const { return scoring_; }
  std::size_t node_count() const { return nodes_.size(); }
  std::size_t word_count() const { return node_of_word_.size(); }
  const std::vector<VocabularyNode>& nodes() const { return nodes_; }
  NodeId node_of_word(WordId word) const { return node_of_word_[word]; }
  int depth(NodeId node) const { return depth_[node]; }

  // A 64-bit digest of the tree (shape, descriptors, weights, k, L, weighting, scoring): equal for
  // the same vocabulary in either file format; stored in binary vocabulary and map files.
  std::uint64_t checksum() const { return checksum_; }

  WordLookup lookup(const PackedDescriptor& descriptor, int levels_up = 0) const;

  // descriptors: CV_8UC1, one 32-byte descriptor per row (an empty Mat gives an empty vector).
  BowVector transform(const cv::Mat& descriptors) const;
  // The same, and the direct index of the features at `levels_up` levels above the words
  // (ORB-SLAM uses L - levels_up = 2).
  BowVector transform(const cv::Mat& descriptors, int levels_up, FeatureVector& features) const;

 private:
  BowVector transform_impl(const cv::Mat& descriptors, int levels_up, FeatureVector* features) const;
  void index_tree();  // validates and builds children_, depth_, word ids

  int branching_;
  int levels_;
  Weighting weighting_;
  Scoring scoring_;
  std::vector<VocabularyNode> nodes_;
  std::vector<std::uint32_t> first_child_;  // per node: start of its children in children_ (size nodes + 1)
  std::vector<NodeId> children_;
  std::vector<PackedDescriptor> child_descriptors_;  // children_'s descriptors, contiguous for the descent
  std::vector<std::uint8_t> depth_;
  std::vector<WordId> word_of_node_;
  std::vector<NodeId> node_of_word_;
  std::uint64_t checksum_ = 0;
};

// The digest Vocabulary::checksum() holds (exposed for the file readers' check).
std::uint64_t vocabulary_checksum(int branching, int levels, Weighting weighting, Scoring scoring,
                                  const std::vector<VocabularyNode>& nodes);

// Rows of a CV_8UC1 descriptor matrix, checked: throws sp::Error unless it has 32 columns.
std::vector<PackedDescriptor> pack_descriptors(const cv::Mat& descriptors);

}  // namespace sp
