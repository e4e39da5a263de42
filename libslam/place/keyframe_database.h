#pragma once
// An inverted index over the keyframes of one map (Gálvez-López & Tardós 2012, section V; the
// queries ORB-SLAM makes of it): for each word, the keyframes whose BowVector holds it, so a query
// scores only keyframes that share words with the image.
//
// Query (relocalisation and, later, loop detection):
//  1. Keyframes sharing words with the query, not excluded; the most shared words, m.
//  2. Those sharing at least min_common_ratio * m words are scored (L1); below min_score dropped.
//  3. Each scored keyframe's group is itself and its `group_size` best covisible neighbours
//     (given by the caller) that were scored too; the group's score is the sum of their scores, its
//     representative the best-scoring member. Groups reaching min_group_ratio of the best group's
//     score give their representative as a candidate, best group first.
// Accumulating over covisible groups favours a place seen by several keyframes over one keyframe
// that matches by chance (a repeated texture, a poster).
#include <cstdint>
#include <functional>
#include <map>
#include <vector>

#include "place/bow_vector.h"

namespace sp {

using KeyframeId = std::int64_t;

struct PlaceQueryOptions {
  double min_common_ratio = 0.8;  // of the most words any keyframe shares with the query
  double min_score = 0.0;         // L1 score a keyframe needs to be considered
  double min_group_ratio = 0.75;  // of the best group score a group needs
  std::size_t group_size = 10;    // covisible neighbours a keyframe's score is accumulated over
};

struct PlaceCandidate {
  KeyframeId keyframe = -1;
  double score = 0.0;        // its own L1 score
  double group_score = 0.0;  // the accumulated score of its group
  std::size_t common_words = 0;
};

class KeyframeDatabase {
 public:
  using Neighbours = std::function<std::vector<KeyframeId>(KeyframeId, std::size_t count)>;
  using Excluded = std::function<bool(KeyframeId)>;

  void add(KeyframeId keyframe, const BowVector& bow);  // replaces an earlier entry of the same id
  void erase(KeyframeId keyframe);
  std::size_t size() const { return vectors_.size(); }
  bool empty() const { return vectors_.empty(); }

  // Best group first (ties: lower keyframe id). `excluded` may be empty (nothing excluded).
  std::vector<PlaceCandidate> query(const BowVector& bow, const Neighbours& neighbours,
                                    const PlaceQueryOptions& options, const Excluded& excluded = {}) const;

 private:
  std::vector<std::vector<KeyframeId>> inverted_;  // per word id: keyframes holding it, ascending
  std::map<KeyframeId, BowVector> vectors_;
};

}  // namespace sp
