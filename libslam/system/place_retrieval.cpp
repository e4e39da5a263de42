#include "system/place_retrieval.h"

#include <algorithm>

#include "core/stopwatch.h"
#include "place/keyframe_database.h"

namespace sp {

RetrievalResult evaluate_retrieval(const Vocabulary& vocabulary, const VocabularyData& database,
                                   const VocabularyData& queries) {
  RetrievalResult result;
  KeyframeDatabase index;
  for (std::size_t i = 0; i < database.descriptors.size(); ++i) {
    index.add(static_cast<KeyframeId>(i), vocabulary.transform(database.descriptors[i]));
    result.database.push_back(database.frames[i]);
  }
  PlaceQueryOptions options;  // every keyframe sharing a word is scored; no covisibility groups
  options.min_common_ratio = 0.0;
  options.group_size = 0;
  options.min_group_ratio = 0.0;
  std::vector<double> times;
  for (std::size_t q = 0; q < queries.descriptors.size(); ++q) {
    const Stopwatch time;
    const std::vector<PlaceCandidate> candidates =
        index.query(vocabulary.transform(queries.descriptors[q]), {}, options);
    times.push_back(time.milliseconds());
    RetrievalQuery query;
    query.frame = queries.frames[q];
    for (const PlaceCandidate& c : candidates) {
      if (c.score > query.score) {
        query.second = query.score;
        query.score = c.score;
        query.best = static_cast<long>(database.frames[static_cast<std::size_t>(c.keyframe)]);
      } else if (c.score > query.second) {
        query.second = c.score;
      }
    }
    result.queries.push_back(query);
  }
  if (!times.empty()) {
    std::nth_element(times.begin(), times.begin() + static_cast<long>(times.size() / 2), times.end());
    result.median_query_ms = times[times.size() / 2];
  }
  return result;
}

}  // namespace sp
