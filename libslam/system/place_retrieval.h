#pragma once
// How well a vocabulary finds places (stillpoint-vocab retrieval): a keyframe database of every
// Nth frame of one sequence, queried with the frames of another (or the same) sequence; each
// query's best-scoring database frame is reported, for scoring against ground truth (a query is
// right when its best match sees the same place; tests/python/test_vocab_cli.py, docs/BENCHMARKS.md).
#include <vector>

#include "place/vocabulary.h"
#include "system/vocabulary_data.h"

namespace sp {

struct RetrievalQuery {
  std::size_t frame = 0;  // in the query sequence
  long best = -1;         // the best database frame (-1: no database frame shares a word)
  double score = 0.0;     // its L1 score
  double second = 0.0;    // the next best score (how distinct the answer is)
};

struct RetrievalResult {
  std::vector<std::size_t> database;  // frames in the database
  std::vector<RetrievalQuery> queries;
  double median_query_ms = 0.0;
};

RetrievalResult evaluate_retrieval(const Vocabulary& vocabulary, const VocabularyData& database,
                                   const VocabularyData& queries);

}  // namespace sp
