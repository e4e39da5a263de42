#include "place/vocabulary_training.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <random>
#include <thread>

#include "core/error.h"

namespace sp {
namespace {

using Members = std::vector<std::uint32_t>;  // indices into the pooled descriptors

struct Cluster {
  PackedDescriptor centre;
  Members members;
  bool splittable = false;  // at least two distinct descriptors
};

struct PendingNode {
  NodeId id;
  Members members;
};

std::uint64_t node_seed(std::uint64_t seed, NodeId node) {
  std::seed_seq sequence{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32), node};
  std::array<std::uint32_t, 2> words{};
  sequence.generate(words.begin(), words.end());
  return (static_cast<std::uint64_t>(words[0]) << 32) | words[1];
}

// A double in [0, 1) from 53 random bits: the same on every standard library.
double uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

PackedDescriptor majority(const std::vector<PackedDescriptor>& pool, const Members& members) {
  int counts[kDescriptorBits] = {};
  for (std::uint32_t m : members) {
    for (int bit = 0; bit < kDescriptorBits; ++bit) counts[bit] += descriptor_bit(pool[m], bit);
  }
  PackedDescriptor centre{};
  const std::size_t n = members.size();
  for (int bit = 0; bit < kDescriptorBits; ++bit) {
    if (2 * static_cast<std::size_t>(counts[bit]) > n) centre[bit / 64] |= std::uint64_t{1} << (bit % 64);
  }
  return centre;
}

// One cluster per distinct descriptor (a node with at most k of them).
std::vector<Cluster> distinct_clusters(const std::vector<PackedDescriptor>& pool, Members members) {
  std::stable_sort(members.begin(), members.end(), [&](std::uint32_t a, std::uint32_t b) { return pool[a] < pool[b]; });
  std::vector<Cluster> clusters;
  for (std::uint32_t m : members) {
    if (clusters.empty() || clusters.back().centre != pool[m]) clusters.push_back({pool[m], {}, false});
    clusters.back().members.push_back(m);
  }
  return clusters;
}

std::size_t distinct_count(const std::vector<PackedDescriptor>& pool, const Members& members, std::size_t enough) {
  std::vector<PackedDescriptor> seen;
  for (std::uint32_t m : members) {
    if (std::find(seen.begin(), seen.end(), pool[m]) == seen.end()) {
      seen.push_back(pool[m]);
      if (seen.size() > enough) break;
    }
  }
  return seen.size();
}

std::vector<PackedDescriptor> seed_centres(const std::vector<PackedDescriptor>& pool, const Members& members, int k,
                                           std::mt19937_64& rng) {
  std::vector<PackedDescriptor> centres;
  centres.push_back(pool[members[static_cast<std::size_t>(uniform(rng) * static_cast<double>(members.size()))]]);
  std::vector<double> nearest(members.size());
  for (std::size_t i = 0; i < members.size(); ++i) nearest[i] = hamming_distance(pool[members[i]], centres[0]);
  while (static_cast<int>(centres.size()) < k) {
    double total = 0.0;
    for (double d : nearest) total += d * d;
    if (total <= 0.0) break;  // fewer distinct descriptors than k
    double target = uniform(rng) * total;
    std::size_t pick = 0;
    for (; pick + 1 < members.size(); ++pick) {
      target -= nearest[pick] * nearest[pick];
      if (target < 0.0) break;
    }
    centres.push_back(pool[members[pick]]);
    for (std::size_t i = 0; i < members.size(); ++i) {
      nearest[i] = std::min(nearest[i], static_cast<double>(hamming_distance(pool[members[i]], centres.back())));
    }
  }
  return centres;
}

SP_POPCOUNT_CLONES std::size_t nearest_centre(const PackedDescriptor& d, const std::vector<PackedDescriptor>& centres) {
  std::size_t best = 0;
  int best_distance = hamming_distance(d, centres[0]);
  for (std::size_t c = 1; c < centres.size(); ++c) {
    const int distance = hamming_distance(d, centres[c]);
    if (distance < best_distance) {
      best_distance = distance;
      best = c;
    }
  }
  return best;
}

std::vector<Cluster> k_medians(const std::vector<PackedDescriptor>& pool, const Members& members,
                               const VocabularyTrainingOptions& options, std::mt19937_64& rng) {
  std::vector<PackedDescriptor> centres = seed_centres(pool, members, options.branching, rng);
  std::vector<std::size_t> assignment(members.size(), SIZE_MAX);
  std::vector<Members> groups;
  for (int iteration = 0; iteration < options.max_iterations; ++iteration) {
    bool changed = false;
    groups.assign(centres.size(), {});
    for (std::size_t i = 0; i < members.size(); ++i) {
      const std::size_t c = nearest_centre(pool[members[i]], centres);
      changed = changed || c != assignment[i];
      assignment[i] = c;
      groups[c].push_back(members[i]);
    }
    if (!changed) break;
    for (std::size_t c = 0; c < centres.size(); ++c) {
      if (!groups[c].empty()) centres[c] = majority(pool, groups[c]);
    }
  }
  std::vector<Cluster> clusters;
  for (std::size_t c = 0; c < centres.size(); ++c) {
    if (!groups[c].empty()) clusters.push_back({centres[c], std::move(groups[c]), false});
  }
  return clusters;
}

std::vector<Cluster> split_node(const std::vector<PackedDescriptor>& pool, const PendingNode& node,
                                const VocabularyTrainingOptions& options) {
  const std::size_t k = static_cast<std::size_t>(options.branching);
  std::vector<Cluster> clusters;
  if (distinct_count(pool, node.members, k) <= k) {
    clusters = distinct_clusters(pool, node.members);
  } else {
    std::mt19937_64 rng(node_seed(options.seed, node.id));
    clusters = k_medians(pool, node.members, options, rng);
  }
  for (Cluster& cluster : clusters) cluster.splittable = distinct_count(pool, cluster.members, 1) > 1;
  return clusters;
}

// Runs work(i) for i in [0, count) on `threads` threads; the results depend only on i.
template <class Work>
void parallel_for(std::size_t count, int threads, Work&& work) {
  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    for (std::size_t i = next++; i < count; i = next++) work(i);
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads && static_cast<std::size_t>(t) < count; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& thread : pool) thread.join();
}

void check_options(const VocabularyTrainingOptions& options) {
  if (options.branching < 2 || options.branching > Vocabulary::kMaxBranching) {
    throw Error("vocabulary training: k = " + std::to_string(options.branching) + ", expected 2 to " +
                std::to_string(Vocabulary::kMaxBranching));
  }
  if (options.levels < 1 || options.levels > Vocabulary::kMaxLevels) {
    throw Error("vocabulary training: L = " + std::to_string(options.levels) + ", expected 1 to " +
                std::to_string(Vocabulary::kMaxLevels));
  }
  if (options.max_iterations < 1) throw Error("vocabulary training: max_iterations must be at least 1");
}

std::vector<VocabularyNode> build_tree(const std::vector<PackedDescriptor>& pool,
                                       const VocabularyTrainingOptions& options, int threads) {
  std::vector<VocabularyNode> nodes(1);
  Members everything(pool.size());
  for (std::size_t i = 0; i < pool.size(); ++i) everything[i] = static_cast<std::uint32_t>(i);
  std::vector<PendingNode> level{{0, std::move(everything)}};
  for (int depth = 0; depth < options.levels && !level.empty(); ++depth) {
    std::vector<std::vector<Cluster>> splits(level.size());
    parallel_for(level.size(), threads, [&](std::size_t i) { splits[i] = split_node(pool, level[i], options); });
    std::vector<PendingNode> next;
    for (std::size_t i = 0; i < level.size(); ++i) {
      for (Cluster& cluster : splits[i]) {
        const NodeId id = static_cast<NodeId>(nodes.size());
        const bool leaf = depth + 1 == options.levels || !cluster.splittable;
        nodes.push_back({level[i].id, leaf, cluster.centre, 0.0});
        if (!leaf) next.push_back({id, std::move(cluster.members)});
      }
    }
    level = std::move(next);
  }
  return nodes;
}

void set_weights(std::vector<VocabularyNode>& nodes, const Vocabulary& shape,
                 const std::vector<std::vector<PackedDescriptor>>& images, Weighting weighting, int threads) {
  if (weighting == Weighting::Tf || weighting == Weighting::Binary) {
    for (VocabularyNode& node : nodes) node.weight = node.leaf ? 1.0 : 0.0;
    return;
  }
  std::vector<std::vector<WordId>> words(images.size());
  parallel_for(images.size(), threads, [&](std::size_t i) {
    for (const PackedDescriptor& d : images[i]) words[i].push_back(shape.lookup(d).word);
    std::sort(words[i].begin(), words[i].end());
    words[i].erase(std::unique(words[i].begin(), words[i].end()), words[i].end());
  });
  std::vector<std::size_t> documents(shape.word_count(), 0);
  std::size_t total = 0;
  for (const auto& list : words) {
    if (list.empty()) continue;
    ++total;
    for (WordId w : list) ++documents[w];
  }
  for (WordId w = 0; w < shape.word_count(); ++w) {
    const double seen = static_cast<double>(std::max<std::size_t>(documents[w], 1));
    nodes[shape.node_of_word(w)].weight = std::log(static_cast<double>(total) / seen);
  }
}

}  // namespace

Vocabulary train_vocabulary(const std::vector<cv::Mat>& images, const VocabularyTrainingOptions& options) {
  check_options(options);
  const int threads =
      options.threads > 0 ? options.threads : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  std::vector<std::vector<PackedDescriptor>> packed(images.size());
  std::vector<PackedDescriptor> pool;
  for (std::size_t i = 0; i < images.size(); ++i) {
    packed[i] = pack_descriptors(images[i]);
    pool.insert(pool.end(), packed[i].begin(), packed[i].end());
  }
  if (pool.size() < 2)
    throw Error("vocabulary training: " + std::to_string(pool.size()) + " descriptors, need at least 2");
  if (pool.size() > UINT32_MAX) throw Error("vocabulary training: more than 2^32 descriptors");
  std::vector<VocabularyNode> nodes = build_tree(pool, options, threads);
  const Vocabulary shape(options.branching, options.levels, options.weighting, Scoring::L1, nodes);
  set_weights(nodes, shape, packed, options.weighting, threads);
  return Vocabulary(options.branching, options.levels, options.weighting, Scoring::L1, std::move(nodes));
}

}  // namespace sp
