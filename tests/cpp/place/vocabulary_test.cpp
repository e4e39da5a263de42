// The vocabulary tree: lookups and scores on a hand-built tree with hand-worked answers, DBoW2
// conformance on a real ORBvoc-format file (../shared), both file formats and their failures, and
// training.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <random>
#include <set>
#include <sstream>

#include "core/error.h"
#include "place/vocabulary.h"
#include "place/vocabulary_io.h"
#include "place/vocabulary_training.h"
#include "support/error_of.h"
#include "support/temp_dir.h"

namespace sp {
namespace {

using testing::TempDir;

using testing::error_of;

constexpr std::uint64_t kOnes = ~std::uint64_t{0};
const PackedDescriptor kZeros{0, 0, 0, 0};
const PackedDescriptor kAllOnes{kOnes, kOnes, kOnes, kOnes};

cv::Mat descriptor_rows(const std::vector<PackedDescriptor>& rows) {
  cv::Mat out(static_cast<int>(rows.size()), kDescriptorBytes, CV_8UC1);
  for (std::size_t r = 0; r < rows.size(); ++r) unpack_descriptor(rows[r], out.ptr<std::uint8_t>(static_cast<int>(r)));
  return out;
}

// root -> A (zeros), B (ones); A -> a1 (zeros), a2 (first word ones); B -> b1 (ones), b2 (first word zero).
// Words in node-id order: a1 = 0, a2 = 1, b1 = 2, b2 = 3; weights 1, 2, 0.5, 1.5.
Vocabulary toy_vocabulary(Weighting weighting = Weighting::TfIdf) {
  std::vector<VocabularyNode> nodes(7);
  nodes[1] = {0, false, kZeros, 0.0};
  nodes[2] = {0, false, kAllOnes, 0.0};
  nodes[3] = {1, true, kZeros, 1.0};
  nodes[4] = {1, true, {kOnes, 0, 0, 0}, 2.0};
  nodes[5] = {2, true, kAllOnes, 0.5};
  nodes[6] = {2, true, {0, kOnes, kOnes, kOnes}, 1.5};
  return Vocabulary(2, 2, weighting, Scoring::L1, nodes);
}

TEST(Vocabulary, HandBuiltTreeGivesTheWordsWeightsAndScoresWorkedOutByHand) {
  const Vocabulary vocabulary = toy_vocabulary();
  EXPECT_EQ(vocabulary.word_count(), 4u);
  EXPECT_EQ(vocabulary.lookup(kZeros).word, 0u);
  EXPECT_EQ(vocabulary.lookup({1, 0, 0, 0}).word, 0u);      // one bit off a1
  EXPECT_EQ(vocabulary.lookup({kOnes, 0, 0, 0}).word, 1u);  // a2 exactly
  EXPECT_EQ(vocabulary.lookup(kAllOnes).word, 2u);
  EXPECT_EQ(vocabulary.lookup({0, kOnes, kOnes, kOnes}).word, 3u);
  // 128 bits set: as far from A as from B, so the first child (A) wins, then a2 (64 bits away, a1 128).
  const WordLookup tie = vocabulary.lookup({kOnes, kOnes, 0, 0});
  EXPECT_EQ(tie.word, 1u);
  EXPECT_EQ(tie.node_at_level, 4u);
  EXPECT_EQ(vocabulary.lookup({kOnes, kOnes, 0, 0}, 1).node_at_level, 1u);  // one level up: A

  // X = {a1, a1, a2}: TF-IDF sums 1 + 1 for a1 and 2 for a2 -> 0.5, 0.5.
  // Y = {a1, b1}: 1 and 0.5 -> 2/3, 1/3.   score = 1 - (|0.5 - 2/3| + 0.5 + 1/3) / 2 = 0.5.
  const cv::Mat x = descriptor_rows({kZeros, {1, 0, 0, 0}, {kOnes, 0, 0, 0}});
  const cv::Mat y = descriptor_rows({kZeros, kAllOnes});
  FeatureVector fx, fy;
  const BowVector bx = vocabulary.transform(x, 1, fx);
  const BowVector by = vocabulary.transform(y, 1, fy);
  ASSERT_EQ(bx.size(), 2u);
  EXPECT_EQ(bx.words[0].first, 0u);
  EXPECT_DOUBLE_EQ(bx.words[0].second, 0.5);
  EXPECT_DOUBLE_EQ(bx.words[1].second, 0.5);
  ASSERT_EQ(by.size(), 2u);
  EXPECT_EQ(by.words[1].first, 2u);
  EXPECT_DOUBLE_EQ(by.words[0].second, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(by.words[1].second, 1.0 / 3.0);
  EXPECT_NEAR(score_l1(bx, by), 0.5, 1e-15);
  EXPECT_NEAR(score_l1(bx, bx), 1.0, 1e-15);
  EXPECT_NEAR(score_l1(bx, vocabulary.transform(descriptor_rows({kAllOnes}))), 0.0, 1e-15);
  // Direct index one level above the words: X's three features under A; Y's first under A, second under B.
  ASSERT_EQ(fx.nodes.size(), 1u);
  EXPECT_EQ(fx.nodes[0].first, 1u);
  EXPECT_EQ(fx.nodes[0].second, (std::vector<std::uint32_t>{0, 1, 2}));
  ASSERT_EQ(fy.nodes.size(), 2u);
  EXPECT_EQ(fy.nodes[1], (std::pair<NodeId, std::vector<std::uint32_t>>{2, {1}}));

  // IDF counts a word once: a1 1, a2 2 -> 1/3, 2/3. Binary: 1 each -> 1/2, 1/2.
  const BowVector idf = toy_vocabulary(Weighting::Idf).transform(x);
  EXPECT_DOUBLE_EQ(idf.words[0].second, 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(idf.words[1].second, 2.0 / 3.0);
  EXPECT_TRUE(vocabulary.transform(cv::Mat()).empty());
  EXPECT_NE(
      error_of([&] { vocabulary.transform(cv::Mat(2, 16, CV_8UC1)); }).find("expected a CV_8UC1 matrix of 32 columns"),
      std::string::npos);
}

TEST(Vocabulary, MisshapenTreesAreRefusedNamingTheNode) {
  std::vector<VocabularyNode> nodes = toy_vocabulary().nodes();
  auto error_with = [&](const std::function<void(std::vector<VocabularyNode>&)>& damage, int k = 2, int levels = 2) {
    std::vector<VocabularyNode> copy = nodes;
    damage(copy);
    return error_of([&] { Vocabulary(k, levels, Weighting::TfIdf, Scoring::L1, copy); });
  };
  EXPECT_NE(error_with([](auto& n) { n[3].parent = 5; }).find("node 3 has parent 5, expected a node listed before it"),
            std::string::npos);
  EXPECT_NE(error_with([](auto& n) { n[5].parent = 3; }).find("node 5 has parent 3, which is a leaf"),
            std::string::npos);
  EXPECT_NE(error_with([](auto& n) { n[5].parent = 1; }).find("node 1 has more than k = 2 children"),
            std::string::npos);
  EXPECT_NE(error_with([](auto&) {}, 2, 1).find("deeper than L = 1"), std::string::npos);
  EXPECT_NE(error_with([](auto& n) { n.resize(5); }).find("inner node 2 has no children"), std::string::npos);
  EXPECT_NE(error_with([](auto& n) { n.resize(1); }).find("no words"), std::string::npos);
  EXPECT_NE(error_with([](auto&) {}, 1).find("branching factor k = 1"), std::string::npos);
}

// ---- DBoW2 conformance (../shared/models/vocab_reference) ------------------------------------

std::filesystem::path reference_dir() {
  return std::filesystem::path(STILLPOINT_SHARED_DIR) / "models" / "vocab_reference";
}

struct ReferenceImage {
  cv::Mat descriptors;
  std::vector<WordId> words;
  BowVector bow;
};

ReferenceImage read_reference_image(int index) {
  ReferenceImage image;
  std::ifstream descriptors(reference_dir() / "dbow2_reference" / ("descriptors_" + std::to_string(index) + ".txt"));
  std::vector<PackedDescriptor> rows;
  for (std::string line; std::getline(descriptors, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    std::uint8_t bytes[kDescriptorBytes];
    for (std::uint8_t& b : bytes) {
      int value;
      fields >> value;
      b = static_cast<std::uint8_t>(value);
    }
    WordId word;
    fields >> word;
    rows.push_back(pack_descriptor(bytes));
    image.words.push_back(word);
  }
  image.descriptors = descriptor_rows(rows);
  std::ifstream bow(reference_dir() / "dbow2_reference" / ("bow_" + std::to_string(index) + ".txt"));
  for (std::string line; std::getline(bow, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    WordId word;
    double weight;
    fields >> word >> weight;
    image.bow.words.emplace_back(word, weight);
  }
  return image;
}

TEST(VocabularyReference, LoadsOrbVocFormatAndReproducesDBoW2WordsWeightsAndScores) {
  const auto file = reference_dir() / "ORBvoc_k10L4_shared.txt";
  if (!std::filesystem::exists(file)) GTEST_SKIP() << file << " not found (../shared is not beside the repository)";
  const Vocabulary vocabulary = load_vocabulary(file);
  EXPECT_EQ(vocabulary.branching(), 10);
  EXPECT_EQ(vocabulary.levels(), 4);
  EXPECT_EQ(vocabulary.word_count(), 9981u);  // DBoW2 itself reports one more: an empty node its reader adds
  EXPECT_EQ(vocabulary.weighting(), Weighting::TfIdf);
  std::vector<BowVector> bows;
  for (int i = 0; i < 4; ++i) {
    const ReferenceImage image = read_reference_image(i);
    ASSERT_GT(image.words.size(), 900u);
    const std::vector<PackedDescriptor> packed = pack_descriptors(image.descriptors);
    for (std::size_t d = 0; d < packed.size(); ++d) ASSERT_EQ(vocabulary.lookup(packed[d]).word, image.words[d]) << d;
    const BowVector bow = vocabulary.transform(image.descriptors);
    ASSERT_EQ(bow.size(), image.bow.size());
    for (std::size_t w = 0; w < bow.size(); ++w) {
      ASSERT_EQ(bow.words[w].first, image.bow.words[w].first);
      ASSERT_NEAR(bow.words[w].second, image.bow.words[w].second, 1e-12);
    }
    bows.push_back(bow);
  }
  std::ifstream scores(reference_dir() / "dbow2_reference" / "scores.txt");
  int compared = 0;
  for (std::string line; std::getline(scores, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    int i, j;
    double expected;
    fields >> i >> j >> expected;
    EXPECT_NEAR(score_l1(bows[static_cast<std::size_t>(i)], bows[static_cast<std::size_t>(j)]), expected, 1e-12)
        << i << " " << j;
    ++compared;
  }
  EXPECT_EQ(compared, 10);  // i <= j

  // Both formats hold the same vocabulary: same checksum, the same word for every descriptor.
  TempDir dir;
  save_vocabulary(vocabulary, dir / "v.spvoc", VocabularyFormat::Binary);
  save_vocabulary(vocabulary, dir / "v.txt", VocabularyFormat::DBoW2Text);
  const Vocabulary binary = load_vocabulary(dir / "v.spvoc");
  const Vocabulary text = load_vocabulary(dir / "v.txt");
  EXPECT_EQ(binary.checksum(), vocabulary.checksum());
  EXPECT_EQ(text.checksum(), vocabulary.checksum());
  const ReferenceImage image = read_reference_image(2);
  for (const PackedDescriptor& d : pack_descriptors(image.descriptors)) {
    ASSERT_EQ(binary.lookup(d).word, vocabulary.lookup(d).word);
    ASSERT_EQ(text.lookup(d).weight, vocabulary.lookup(d).weight);
  }
}

// ---- file formats -----------------------------------------------------------------------------

std::string file_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const std::filesystem::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

TEST(VocabularyFiles, RoundTripsAreExactInBothFormats) {
  TempDir dir;
  const Vocabulary vocabulary = toy_vocabulary(Weighting::Idf);
  write_vocabulary_binary(vocabulary, dir / "a.spvoc");
  write_vocabulary_binary(load_vocabulary(dir / "a.spvoc"), dir / "b.spvoc");
  EXPECT_EQ(file_bytes(dir / "a.spvoc"), file_bytes(dir / "b.spvoc"));
  write_dbow2_text(load_vocabulary(dir / "b.spvoc"), dir / "c.txt");
  write_dbow2_text(load_vocabulary(dir / "c.txt"), dir / "d.txt");
  EXPECT_EQ(file_bytes(dir / "c.txt"), file_bytes(dir / "d.txt"));
  EXPECT_EQ(load_vocabulary(dir / "d.txt").checksum(), vocabulary.checksum());
  EXPECT_EQ(load_vocabulary(dir / "d.txt").weighting(), Weighting::Idf);
  EXPECT_EQ(detect_vocabulary_format(dir / "a.spvoc"), VocabularyFormat::Binary);
  EXPECT_EQ(detect_vocabulary_format(dir / "c.txt"), VocabularyFormat::DBoW2Text);
  EXPECT_EQ(file_bytes(dir / "c.txt").substr(0, 10), "2 2  0 2\n0");  // DBoW2's header: k L scoring weighting
}

TEST(VocabularyFiles, TruncatedForeignNewerAndCorruptFilesAreRefusedClearly) {
  TempDir dir;
  const Vocabulary vocabulary = toy_vocabulary();
  write_vocabulary_binary(vocabulary, dir / "v.spvoc");
  const std::string good = file_bytes(dir / "v.spvoc");

  EXPECT_NE(error_of([&] { load_vocabulary(dir / "missing.spvoc"); }).find("missing.spvoc: no such vocabulary file"),
            std::string::npos);
  write_bytes(dir / "cut.spvoc", good.substr(0, good.size() - 20));
  EXPECT_NE(error_of([&] { load_vocabulary(dir / "cut.spvoc"); }).find("truncated or damaged"), std::string::npos);
  write_bytes(dir / "header.spvoc", good.substr(0, 12));
  EXPECT_NE(error_of([&] { load_vocabulary(dir / "header.spvoc"); }).find("truncated"), std::string::npos);
  std::string flipped = good;
  flipped[48 + 48 * 3 + 12] ^= 0x10;  // a descriptor bit of node 3
  write_bytes(dir / "flipped.spvoc", flipped);
  EXPECT_NE(error_of([&] { load_vocabulary(dir / "flipped.spvoc"); }).find("corrupt: its checksum does not match"),
            std::string::npos);
  std::string newer = good;
  newer[8] = 9;  // format version 9
  write_bytes(dir / "newer.spvoc", newer);
  EXPECT_NE(error_of([&] { load_vocabulary(dir / "newer.spvoc"); }).find("version 9, newer than this build reads (1)"),
            std::string::npos);
  write_bytes(dir / "image.png", std::string("\x89PNG\r\n\x1a\n\0\0\0\rIHDR", 16));
  EXPECT_NE(
      error_of([&] { load_vocabulary(dir / "image.png"); }).find("not a DBoW2 text vocabulary (it holds binary data)"),
      std::string::npos);
  write_bytes(dir / "empty.txt", "");
  EXPECT_NE(error_of([&] { load_vocabulary(dir / "empty.txt"); }).find("empty file"), std::string::npos);

  write_dbow2_text(vocabulary, dir / "v.txt");
  std::string text = file_bytes(dir / "v.txt");
  auto with_line = [&](int line, const std::string& replacement) {
    std::istringstream lines(text);
    std::string out, current;
    for (int n = 1; std::getline(lines, current); ++n) out += (n == line ? replacement : current) + "\n";
    write_bytes(dir / "edited.txt", out);
    return error_of([&] { load_vocabulary(dir / "edited.txt"); });
  };
  EXPECT_NE(with_line(1, "10 6 2 0").find("edited.txt:1: scoring 2 (DBoW2 CHI_SQUARE) is not supported"),
            std::string::npos);
  EXPECT_NE(with_line(1, "10 six 0 0").find("edited.txt:1: expected the depth L"), std::string::npos);
  EXPECT_NE(with_line(1, "10 6 0 7").find("weighting 7, expected 0 (TF_IDF)"), std::string::npos);
  std::string bad_byte = "1 1 300";
  for (int b = 1; b < kDescriptorBytes; ++b) bad_byte += " 0";
  EXPECT_NE(with_line(4, bad_byte + " 1").find("edited.txt:4: descriptor byte 0 is 300, expected 0 to 255"),
            std::string::npos);
  EXPECT_NE(with_line(4, "1 1 0 0").find("edited.txt:4: expected a descriptor byte"), std::string::npos);
  EXPECT_NE(with_line(4, "9 1" + bad_byte.substr(7)).find("node 3 has parent 9"), std::string::npos);
  EXPECT_NE(with_line(4, bad_byte.substr(0, 4) + "0" + bad_byte.substr(7) + " 1 extra").find("unexpected text after"),
            std::string::npos);
}

// ---- training -----------------------------------------------------------------------------------

// 16 random centres far apart (~128 bits), each image holding noisy copies (<= 3 bits flipped) of
// some of them: centre 0 in every image, centre c > 0 in image c % 4 only.
std::vector<cv::Mat> clustered_images(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<PackedDescriptor> centres(16);
  for (auto& c : centres) c = {rng(), rng(), rng(), rng()};
  std::vector<std::vector<PackedDescriptor>> images(4);
  for (int copy = 0; copy < 30; ++copy) {
    for (std::size_t c = 0; c < centres.size(); ++c) {
      PackedDescriptor d = centres[c];
      for (int flip = 0; flip < static_cast<int>(rng() % 4); ++flip) {
        const int bit = static_cast<int>(rng() % kDescriptorBits);
        d[bit / 64] ^= std::uint64_t{1} << (bit % 64);
      }
      if (c == 0) {
        images[static_cast<std::size_t>(copy % 4)].push_back(d);
      } else {
        images[c % 4].push_back(d);
      }
    }
  }
  std::vector<cv::Mat> out;
  for (const auto& image : images) out.push_back(descriptor_rows(image));
  return out;
}

TEST(VocabularyTraining, FindsTheClustersAndWeighsWordsByTheImagesThatHoldThem) {
  const std::vector<cv::Mat> images = clustered_images(7);
  VocabularyTrainingOptions options;
  options.branching = 16;
  options.levels = 1;
  const Vocabulary vocabulary = train_vocabulary(images, options);
  ASSERT_EQ(vocabulary.word_count(), 16u);
  // Every noisy copy of one centre lands in one word, each centre in its own.
  std::vector<std::set<WordId>> words_of_image(images.size());
  for (std::size_t i = 0; i < images.size(); ++i) {
    for (const PackedDescriptor& d : pack_descriptors(images[i])) words_of_image[i].insert(vocabulary.lookup(d).word);
  }
  const WordId common = vocabulary.lookup(pack_descriptors(images[0])[0]).word;
  for (const auto& words : words_of_image) EXPECT_TRUE(words.count(common));
  EXPECT_DOUBLE_EQ(vocabulary.nodes()[vocabulary.node_of_word(common)].weight, 0.0);  // ln(4 / 4)
  int rare = 0;
  for (WordId w = 0; w < vocabulary.word_count(); ++w) {
    if (w == common) continue;
    EXPECT_NEAR(vocabulary.nodes()[vocabulary.node_of_word(w)].weight, std::log(4.0), 1e-12) << w;  // one image
    ++rare;
  }
  EXPECT_EQ(rare, 15);
  // The common word carries no weight, so an image's vector holds only its own centres.
  EXPECT_EQ(vocabulary.transform(images[1]).size(), 4u);  // centres 1, 5, 9, 13
}

TEST(VocabularyTraining, SameSeedSameFileWhateverTheThreadCountAnotherSeedAnotherTree) {
  std::vector<cv::Mat> images = clustered_images(11);
  std::mt19937_64 rng(3);
  for (auto& image : images) {  // plus random descriptors, so that the deeper levels have work
    cv::Mat noise(200, kDescriptorBytes, CV_8UC1);
    for (int r = 0; r < noise.rows; ++r) {
      for (int c = 0; c < noise.cols; ++c) noise.at<std::uint8_t>(r, c) = static_cast<std::uint8_t>(rng());
    }
    cv::vconcat(image, noise, image);
  }
  VocabularyTrainingOptions options;
  options.branching = 5;
  options.levels = 3;
  options.threads = 1;
  TempDir dir;
  write_vocabulary_binary(train_vocabulary(images, options), dir / "one.spvoc");
  options.threads = 3;
  const Vocabulary parallel = train_vocabulary(images, options);
  write_vocabulary_binary(parallel, dir / "three.spvoc");
  EXPECT_EQ(file_bytes(dir / "one.spvoc"), file_bytes(dir / "three.spvoc"));
  EXPECT_GT(parallel.word_count(), 25u);
  EXPECT_LE(parallel.word_count(), 125u);
  options.seed = 2;
  EXPECT_NE(train_vocabulary(images, options).checksum(), parallel.checksum());
  EXPECT_NE(error_of([&] { train_vocabulary({cv::Mat()}, options); }).find("0 descriptors, need at least 2"),
            std::string::npos);
  options.branching = 1;
  EXPECT_NE(error_of([&] { train_vocabulary(images, options); }).find("k = 1, expected 2"), std::string::npos);
}

}  // namespace
}  // namespace sp
