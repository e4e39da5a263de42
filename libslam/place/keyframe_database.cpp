#include "place/keyframe_database.h"

#include <algorithm>

namespace sp {

void KeyframeDatabase::add(KeyframeId keyframe, const BowVector& bow) {
  if (vectors_.count(keyframe)) erase(keyframe);
  for (const auto& [word, weight] : bow.words) {
    if (word >= inverted_.size()) inverted_.resize(static_cast<std::size_t>(word) + 1);
    std::vector<KeyframeId>& list = inverted_[word];
    list.insert(std::upper_bound(list.begin(), list.end(), keyframe), keyframe);
  }
  vectors_.emplace(keyframe, bow);
}

void KeyframeDatabase::erase(KeyframeId keyframe) {
  const auto it = vectors_.find(keyframe);
  if (it == vectors_.end()) return;
  for (const auto& [word, weight] : it->second.words) {
    std::vector<KeyframeId>& list = inverted_[word];
    const auto position = std::lower_bound(list.begin(), list.end(), keyframe);
    if (position != list.end() && *position == keyframe) list.erase(position);
  }
  vectors_.erase(it);
}

std::vector<PlaceCandidate> KeyframeDatabase::query(const BowVector& bow, const Neighbours& neighbours,
                                                    const PlaceQueryOptions& options, const Excluded& excluded) const {
  // Shared words per keyframe, counted in a dense table (keyframe ids of a map are dense: they
  // are handed out in order, culling leaves a few gaps): a map of counters cost 10x more at
  // 10,000 keyframes (docs/BENCHMARKS.md).
  if (vectors_.empty()) return {};
  const KeyframeId first = vectors_.begin()->first;
  std::vector<std::uint32_t> counts(static_cast<std::size_t>(vectors_.rbegin()->first - first + 1), 0);
  for (const auto& [word, weight] : bow.words) {
    if (word >= inverted_.size()) continue;
    for (KeyframeId keyframe : inverted_[word]) ++counts[static_cast<std::size_t>(keyframe - first)];
  }
  std::vector<std::pair<KeyframeId, std::size_t>> common;
  for (std::size_t i = 0; i < counts.size(); ++i) {
    const KeyframeId keyframe = first + static_cast<KeyframeId>(i);
    if (counts[i] > 0 && (!excluded || !excluded(keyframe))) common.emplace_back(keyframe, counts[i]);
  }
  std::size_t most = 0;
  for (const auto& [keyframe, count] : common) most = std::max(most, count);
  const double min_common = options.min_common_ratio * static_cast<double>(most);
  std::map<KeyframeId, PlaceCandidate> scored;
  for (const auto& [keyframe, count] : common) {
    if (static_cast<double>(count) < min_common) continue;
    const double score = score_l1(bow, vectors_.at(keyframe));
    if (score >= options.min_score) scored[keyframe] = {keyframe, score, 0.0, count};
  }
  std::map<KeyframeId, PlaceCandidate> groups;  // by representative
  double best_group = 0.0;
  for (const auto& [keyframe, candidate] : scored) {
    PlaceCandidate best = candidate;
    double group = candidate.score;
    for (KeyframeId neighbour : neighbours ? neighbours(keyframe, options.group_size) : std::vector<KeyframeId>{}) {
      const auto it = scored.find(neighbour);
      if (it == scored.end()) continue;
      group += it->second.score;
      if (it->second.score > best.score) best = it->second;
    }
    best.group_score = group;
    best_group = std::max(best_group, group);
    auto [slot, inserted] = groups.emplace(best.keyframe, best);
    if (!inserted) slot->second.group_score = std::max(slot->second.group_score, group);
  }
  std::vector<PlaceCandidate> out;
  for (const auto& [keyframe, candidate] : groups) {
    if (candidate.group_score >= options.min_group_ratio * best_group) out.push_back(candidate);
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const PlaceCandidate& a, const PlaceCandidate& b) { return a.group_score > b.group_score; });
  return out;
}

}  // namespace sp
