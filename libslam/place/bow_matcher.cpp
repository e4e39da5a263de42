#include "place/bow_matcher.h"

#include <climits>

#include "feature/orb_extractor.h"

namespace sp {

std::vector<Match> match_by_words(const cv::Mat& query_descriptors, const FeatureVector& query_words,
                                  const std::vector<cv::KeyPoint>& query_keypoints, const std::vector<bool>& usable,
                                  const cv::Mat& train_descriptors, const FeatureVector& train_words,
                                  const std::vector<cv::KeyPoint>& train_keypoints, const BowMatchOptions& options) {
  std::vector<Match> best_for_train(static_cast<std::size_t>(train_descriptors.rows));
  auto q = query_words.nodes.begin();
  auto t = train_words.nodes.begin();
  while (q != query_words.nodes.end() && t != train_words.nodes.end()) {
    if (q->first < t->first) {
      ++q;
      continue;
    }
    if (t->first < q->first) {
      ++t;
      continue;
    }
    for (std::uint32_t i : q->second) {
      if (i >= usable.size() || !usable[i]) continue;
      int best = INT_MAX, second = INT_MAX;
      int best_train = -1;
      for (std::uint32_t j : t->second) {
        const int distance = descriptor_distance(query_descriptors.ptr<std::uint8_t>(static_cast<int>(i)),
                                                 train_descriptors.ptr<std::uint8_t>(static_cast<int>(j)));
        if (distance < best) {
          second = best;
          best = distance;
          best_train = static_cast<int>(j);
        } else if (distance < second) {
          second = distance;
        }
      }
      if (best_train < 0 || best > options.max_distance) continue;
      if (second != INT_MAX && static_cast<double>(best) >= options.ratio * second) continue;
      Match& slot = best_for_train[static_cast<std::size_t>(best_train)];
      if (slot.query < 0 || best < slot.distance) slot = {static_cast<int>(i), best_train, best};
    }
    ++q;
    ++t;
  }
  std::vector<Match> matches;
  for (const Match& m : best_for_train) {
    if (m.query >= 0) matches.push_back(m);
  }
  return options.check_rotation ? filter_by_rotation(matches, query_keypoints, train_keypoints) : matches;
}

}  // namespace sp
