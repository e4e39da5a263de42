// The keyframe database's queries and BoW-guided matching, on hand-made vectors and descriptors.
#include <gtest/gtest.h>

#include <random>

#include "place/bow_matcher.h"
#include "place/keyframe_database.h"

namespace sp {
namespace {

BowVector bow(std::vector<std::pair<WordId, double>> words) {
  BowVector v{std::move(words)};
  normalise_l1(v);
  return v;
}

TEST(KeyframeDatabase, ScoresKeyframesSharingWordsAndAccumulatesOverCovisibleGroups) {
  KeyframeDatabase database;
  database.add(1, bow({{1, 1.0}, {2, 1.0}, {3, 1.0}}));  // shares three words with the query
  database.add(2, bow({{1, 1.0}, {2, 1.0}, {9, 1.0}}));  // two
  database.add(3, bow({{7, 1.0}, {8, 1.0}}));            // none
  database.add(4, bow({{1, 1.0}, {2, 1.0}, {3, 1.0}, {4, 1.0}}));
  const BowVector query = bow({{1, 1.0}, {2, 1.0}, {3, 1.0}, {4, 1.0}});
  PlaceQueryOptions options;
  options.min_common_ratio = 0.0;
  options.min_group_ratio = 0.0;
  std::vector<PlaceCandidate> found = database.query(query, {}, options);
  ASSERT_EQ(found.size(), 3u);  // keyframe 3 shares no word
  EXPECT_EQ(found[0].keyframe, 4);
  EXPECT_NEAR(found[0].score, 1.0, 1e-12);
  EXPECT_EQ(found[1].keyframe, 1);
  EXPECT_NEAR(found[1].score, 0.75, 1e-12);  // 1 - (3 * |1/4 - 1/3| + 1/4) / 2
  EXPECT_EQ(found[1].common_words, 3u);

  // min_common_ratio 0.8 of the most shared words (4): only keyframe 4 (3 < 3.2).
  options.min_common_ratio = 0.8;
  EXPECT_EQ(database.query(query, {}, options).size(), 1u);

  // Groups: 1 and 2 are covisible; together (0.75 + 0.5) they outscore 4 alone, whose
  // representative stays 4, and the group of 1 is represented by its best member, 1.
  options.min_common_ratio = 0.0;
  const auto neighbours = [](KeyframeId k, std::size_t) {
    return k == 1 ? std::vector<KeyframeId>{2} : k == 2 ? std::vector<KeyframeId>{1} : std::vector<KeyframeId>{};
  };
  found = database.query(query, neighbours, options);
  ASSERT_EQ(found.size(), 2u);
  EXPECT_EQ(found[0].keyframe, 1);
  EXPECT_NEAR(found[0].group_score, 1.25, 1e-12);
  EXPECT_EQ(found[1].keyframe, 4);
  options.min_group_ratio = 0.9;  // 4's group (1.0) is below 0.9 * 1.25
  EXPECT_EQ(database.query(query, neighbours, options).size(), 1u);

  options.min_group_ratio = 0.0;
  EXPECT_EQ(database.query(query, {}, options, [](KeyframeId k) { return k == 4; })[0].keyframe, 1);
  database.erase(4);
  database.erase(4);  // erasing twice is harmless
  EXPECT_EQ(database.size(), 3u);
  EXPECT_EQ(database.query(query, {}, options)[0].keyframe, 1);
  database.add(1, bow({{8, 1.0}}));  // re-adding replaces
  EXPECT_EQ(database.query(query, {}, options)[0].keyframe, 2);
}

cv::Mat random_rows(int rows, std::mt19937& rng) {
  cv::Mat out(rows, 32, CV_8UC1);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < 32; ++c) out.at<std::uint8_t>(r, c) = static_cast<std::uint8_t>(rng());
  }
  return out;
}

TEST(BowMatcher, MatchesOnlyWithinSharedNodesWithRatioAndUsability) {
  std::mt19937 rng(4);
  const cv::Mat query = random_rows(4, rng);
  cv::Mat train = random_rows(5, rng);
  query.row(0).copyTo(train.row(3));  // train 3 = query 0 exactly
  query.row(1).copyTo(train.row(1));
  train.at<std::uint8_t>(1, 0) ^= 0x07;  // train 1 = query 1 with 3 bits flipped
  query.row(2).copyTo(train.row(4));     // train 4 = query 2, but under another node
  FeatureVector query_words{{{10, {0, 1}}, {20, {2}}, {30, {3}}}};
  FeatureVector train_words{{{10, {0, 1, 2, 3}}, {25, {4}}}};
  const std::vector<cv::KeyPoint> keypoints(5, cv::KeyPoint(0, 0, 1, 0));
  BowMatchOptions options;
  options.check_rotation = false;
  std::vector<Match> matches =
      match_by_words(query, query_words, keypoints, {true, true, true, true}, train, train_words, keypoints, options);
  ASSERT_EQ(matches.size(), 2u);
  EXPECT_EQ(matches[0].query, 1);
  EXPECT_EQ(matches[0].train, 1);
  EXPECT_EQ(matches[0].distance, 3);
  EXPECT_EQ(matches[1].query, 0);
  EXPECT_EQ(matches[1].train, 3);
  matches =
      match_by_words(query, query_words, keypoints, {false, true, true, true}, train, train_words, keypoints, options);
  ASSERT_EQ(matches.size(), 1u);  // query 0 has no map point
  EXPECT_EQ(matches[0].query, 1);
}

}  // namespace
}  // namespace sp
