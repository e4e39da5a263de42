#include "place/vocabulary.h"

#include <algorithm>
#include <bit>
#include <cstring>

#include "core/error.h"

namespace sp {
namespace {

// splitmix64's finaliser: every input bit reaches every output bit.
std::uint64_t mix(std::uint64_t x) {
  x ^= x >> 30;
  x *= 0xbf58476d1ce4e5b9ULL;
  x ^= x >> 27;
  x *= 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

class Digest {
 public:
  void add(std::uint64_t word) { state_ = (state_ ^ mix(word)) * kPrime; }
  std::uint64_t value() const { return mix(state_); }

 private:
  static constexpr std::uint64_t kPrime = 0x100000001b3ULL;  // FNV-1a's 64-bit prime
  std::uint64_t state_ = 0xcbf29ce484222325ULL;              // and offset basis
};

std::uint64_t double_bits(double value) {
  std::uint64_t bits;
  std::memcpy(&bits, &value, sizeof bits);
  return bits;
}

std::string node_text(std::size_t id) { return "node " + std::to_string(id); }

}  // namespace

const char* weighting_name(Weighting weighting) {
  switch (weighting) {
    case Weighting::TfIdf:
      return "tf-idf";
    case Weighting::Tf:
      return "tf";
    case Weighting::Idf:
      return "idf";
    case Weighting::Binary:
      return "binary";
  }
  return "unknown";
}

const char* scoring_name(Scoring) { return "l1"; }

std::uint64_t vocabulary_checksum(int branching, int levels, Weighting weighting, Scoring scoring,
                                  const std::vector<VocabularyNode>& nodes) {
  Digest digest;
  digest.add(static_cast<std::uint64_t>(branching));
  digest.add(static_cast<std::uint64_t>(levels));
  digest.add(static_cast<std::uint64_t>(weighting));
  digest.add(static_cast<std::uint64_t>(scoring));
  digest.add(nodes.size());
  for (const VocabularyNode& node : nodes) {
    digest.add((static_cast<std::uint64_t>(node.parent) << 1) | (node.leaf ? 1U : 0U));
    for (std::uint64_t word : node.descriptor) digest.add(word);
    digest.add(double_bits(node.weight));
  }
  return digest.value();
}

Vocabulary::Vocabulary(int branching, int levels, Weighting weighting, Scoring scoring,
                       std::vector<VocabularyNode> nodes)
    : branching_(branching), levels_(levels), weighting_(weighting), scoring_(scoring), nodes_(std::move(nodes)) {
  if (branching_ < 2 || branching_ > kMaxBranching) {
    throw Error("vocabulary: branching factor k = " + std::to_string(branching_) + ", expected 2 to " +
                std::to_string(kMaxBranching));
  }
  if (levels_ < 1 || levels_ > kMaxLevels) {
    throw Error("vocabulary: depth L = " + std::to_string(levels_) + ", expected 1 to " + std::to_string(kMaxLevels));
  }
  index_tree();
  checksum_ = vocabulary_checksum(branching_, levels_, weighting_, scoring_, nodes_);
}

void Vocabulary::index_tree() {
  const std::size_t n = nodes_.size();
  if (n < 2) throw Error("vocabulary: no words (the tree has only its root)");
  if (n > UINT32_MAX - 1) throw Error("vocabulary: too many nodes (" + std::to_string(n) + ")");
  if (nodes_[0].leaf || nodes_[0].parent != 0) throw Error("vocabulary: node 0 must be the root (an inner node)");
  std::vector<std::uint32_t> child_count(n, 0);
  depth_.assign(n, 0);
  for (std::size_t i = 1; i < n; ++i) {
    const NodeId parent = nodes_[i].parent;
    if (parent >= i) {
      throw Error("vocabulary: " + node_text(i) + " has parent " + std::to_string(parent) +
                  ", expected a node listed before it");
    }
    if (nodes_[parent].leaf) {
      throw Error("vocabulary: " + node_text(i) + " has parent " + std::to_string(parent) + ", which is a leaf (word)");
    }
    if (++child_count[parent] > static_cast<std::uint32_t>(branching_)) {
      throw Error("vocabulary: " + node_text(parent) + " has more than k = " + std::to_string(branching_) +
                  " children");
    }
    depth_[i] = static_cast<std::uint8_t>(depth_[parent] + 1);
    if (depth_[i] > levels_) {
      throw Error("vocabulary: " + node_text(i) + " is at depth " + std::to_string(depth_[i]) +
                  ", deeper than L = " + std::to_string(levels_));
    }
  }
  first_child_.assign(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (!nodes_[i].leaf && child_count[i] == 0) throw Error("vocabulary: inner " + node_text(i) + " has no children");
    first_child_[i + 1] = first_child_[i] + child_count[i];
  }
  children_.resize(n - 1);
  child_descriptors_.resize(n - 1);
  std::vector<std::uint32_t> filled(first_child_.begin(), first_child_.end() - 1);
  word_of_node_.assign(n, UINT32_MAX);
  node_of_word_.clear();
  for (std::size_t i = 1; i < n; ++i) {
    const std::uint32_t slot = filled[nodes_[i].parent]++;
    children_[slot] = static_cast<NodeId>(i);
    child_descriptors_[slot] = nodes_[i].descriptor;
    if (nodes_[i].leaf) {
      word_of_node_[i] = static_cast<WordId>(node_of_word_.size());
      node_of_word_.push_back(static_cast<NodeId>(i));
    }
  }
}

SP_POPCOUNT_CLONES WordLookup Vocabulary::lookup(const PackedDescriptor& descriptor, int levels_up) const {
  const int target_depth = std::max(0, levels_ - levels_up);
  NodeId node = 0;
  NodeId at_level = 0;
  while (!nodes_[node].leaf) {
    const std::uint32_t begin = first_child_[node];
    const std::uint32_t end = first_child_[node + 1];
    std::uint32_t best = begin;
    int best_distance = hamming_distance(descriptor, child_descriptors_[begin]);
    for (std::uint32_t c = begin + 1; c < end; ++c) {
      const int distance = hamming_distance(descriptor, child_descriptors_[c]);
      if (distance < best_distance) {
        best_distance = distance;
        best = c;
      }
    }
    node = children_[best];
    if (depth_[node] <= target_depth) at_level = node;
  }
  return {word_of_node_[node], nodes_[node].weight, node, at_level};
}

BowVector Vocabulary::transform(const cv::Mat& descriptors) const { return transform_impl(descriptors, 0, nullptr); }

BowVector Vocabulary::transform(const cv::Mat& descriptors, int levels_up, FeatureVector& features) const {
  return transform_impl(descriptors, levels_up, &features);
}

BowVector Vocabulary::transform_impl(const cv::Mat& descriptors, int levels_up, FeatureVector* features) const {
  const std::vector<PackedDescriptor> packed = pack_descriptors(descriptors);
  struct Hit {
    WordId word;
    double weight;
    NodeId node;
    std::uint32_t feature;
  };
  std::vector<Hit> hits;
  hits.reserve(packed.size());
  for (std::size_t i = 0; i < packed.size(); ++i) {
    const WordLookup found = lookup(packed[i], levels_up);
    // A word of weight 0 (in every training image) says nothing about the place.
    if (found.weight > 0.0)
      hits.push_back({found.word, found.weight, found.node_at_level, static_cast<std::uint32_t>(i)});
  }
  // Stable: a word's weights are summed in feature order, as a map accumulating them would.
  std::stable_sort(hits.begin(), hits.end(), [](const Hit& a, const Hit& b) { return a.word < b.word; });
  const bool accumulate = weighting_ == Weighting::TfIdf || weighting_ == Weighting::Tf;
  BowVector bow;
  for (const Hit& hit : hits) {
    if (!bow.words.empty() && bow.words.back().first == hit.word) {
      if (accumulate) bow.words.back().second += hit.weight;
    } else {
      bow.words.emplace_back(hit.word, hit.weight);
    }
  }
  normalise_l1(bow);
  if (features) {
    features->nodes.clear();
    std::stable_sort(hits.begin(), hits.end(), [](const Hit& a, const Hit& b) { return a.node < b.node; });
    for (const Hit& hit : hits) {
      if (features->nodes.empty() || features->nodes.back().first != hit.node)
        features->nodes.push_back({hit.node, {}});
      features->nodes.back().second.push_back(hit.feature);
    }
    for (auto& [node, list] : features->nodes) std::sort(list.begin(), list.end());
  }
  return bow;
}

std::vector<PackedDescriptor> pack_descriptors(const cv::Mat& descriptors) {
  if (descriptors.empty()) return {};
  if (descriptors.type() != CV_8UC1 || descriptors.cols != kDescriptorBytes) {
    throw Error("descriptors: expected a CV_8UC1 matrix of " + std::to_string(kDescriptorBytes) +
                " columns (one 256-bit descriptor per row), got " + std::to_string(descriptors.cols) +
                " columns of type " + std::to_string(descriptors.type()));
  }
  std::vector<PackedDescriptor> packed(static_cast<std::size_t>(descriptors.rows));
  for (int r = 0; r < descriptors.rows; ++r)
    packed[static_cast<std::size_t>(r)] = pack_descriptor(descriptors.ptr<std::uint8_t>(r));
  return packed;
}

}  // namespace sp
