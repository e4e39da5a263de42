// Vocabulary benchmarks: loading a full-size (k = 10, L = 6: 10^6 words, like ORBvoc.txt) vocabulary
// in both formats, and the per-frame work (1000 descriptors -> BowVector + direct index; one score).
//   build/tests/bench_place [--benchmark_repetitions=3]
// The vocabulary is a random tree of the full shape (load time depends on the shape, not on what
// the centres are), written to a temporary folder once per run.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <map>
#include <random>
#include <set>

#include "place/keyframe_database.h"
#include "place/vocabulary_io.h"

namespace {

namespace fs = std::filesystem;
constexpr int kBranching = 10;
constexpr int kLevels = 6;
constexpr int kFrameFeatures = 1000;

sp::PackedDescriptor random_descriptor(std::mt19937_64& rng) { return {rng(), rng(), rng(), rng()}; }

sp::Vocabulary full_tree() {
  std::mt19937_64 rng(1);
  std::vector<sp::VocabularyNode> nodes(1);
  std::vector<sp::NodeId> level{0};
  for (int depth = 1; depth <= kLevels; ++depth) {
    std::vector<sp::NodeId> next;
    for (sp::NodeId parent : level) {
      for (int c = 0; c < kBranching; ++c) {
        next.push_back(static_cast<sp::NodeId>(nodes.size()));
        nodes.push_back(
            {parent, depth == kLevels, random_descriptor(rng), depth == kLevels ? 1.0 + (rng() % 1000) / 100.0 : 0.0});
      }
    }
    level = std::move(next);
  }
  return sp::Vocabulary(kBranching, kLevels, sp::Weighting::TfIdf, sp::Scoring::L1, std::move(nodes));
}

struct Files {
  fs::path folder = fs::temp_directory_path() / "stillpoint_bench_place";
  fs::path binary = folder / "full.spvoc";
  fs::path text = folder / "full.txt";
  Files() {
    fs::create_directories(folder);
    const sp::Vocabulary vocabulary = full_tree();
    sp::write_vocabulary_binary(vocabulary, binary);
    sp::write_dbow2_text(vocabulary, text);
  }
  ~Files() {
    std::error_code ignored;
    fs::remove_all(folder, ignored);
  }
};

const Files& files() {
  static const Files instance;
  return instance;
}

cv::Mat frame_descriptors() {
  std::mt19937_64 rng(2);
  cv::Mat out(kFrameFeatures, sp::kDescriptorBytes, CV_8UC1);
  for (int r = 0; r < out.rows; ++r) {
    for (int c = 0; c < out.cols; ++c) out.at<std::uint8_t>(r, c) = static_cast<std::uint8_t>(rng());
  }
  return out;
}

void BM_LoadBinary1MWords(benchmark::State& state) {
  const fs::path path = files().binary;
  for (auto _ : state) benchmark::DoNotOptimize(sp::read_vocabulary_binary(path).word_count());
  state.counters["MB"] = static_cast<double>(fs::file_size(path)) / 1e6;
}
BENCHMARK(BM_LoadBinary1MWords)->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_LoadDBoW2Text1MWords(benchmark::State& state) {
  const fs::path path = files().text;
  for (auto _ : state) benchmark::DoNotOptimize(sp::read_dbow2_text(path).word_count());
  state.counters["MB"] = static_cast<double>(fs::file_size(path)) / 1e6;
}
BENCHMARK(BM_LoadDBoW2Text1MWords)->Unit(benchmark::kMillisecond)->Iterations(2);

void BM_Transform1000Descriptors(benchmark::State& state) {
  const sp::Vocabulary vocabulary = sp::read_vocabulary_binary(files().binary);
  const cv::Mat descriptors = frame_descriptors();
  for (auto _ : state) {
    sp::FeatureVector features;
    benchmark::DoNotOptimize(vocabulary.transform(descriptors, 4, features).size());
  }
}
BENCHMARK(BM_Transform1000Descriptors)->Unit(benchmark::kMillisecond);

void BM_ScoreL1(benchmark::State& state) {
  const sp::Vocabulary vocabulary = sp::read_vocabulary_binary(files().binary);
  const sp::BowVector a = vocabulary.transform(frame_descriptors());
  const sp::BowVector b = vocabulary.transform(frame_descriptors().rowRange(0, 500));
  for (auto _ : state) benchmark::DoNotOptimize(sp::score_l1(a, b));
}
BENCHMARK(BM_ScoreL1)->Unit(benchmark::kMicrosecond);

// A keyframe database of N keyframes, queried with another image's words: the relocalisation
// query as the map grows. Each image is 500 distinct words drawn uniformly from the default
// vocabulary's 10^4 (real images share words more unevenly; uniform is the mid case), L1-normalised.
sp::BowVector random_words(std::mt19937_64& rng) {
  constexpr int kVocabularyWords = 10000, kImageWords = 500;
  std::set<sp::WordId> words;
  while (words.size() < kImageWords) words.insert(static_cast<sp::WordId>(rng() % kVocabularyWords));
  sp::BowVector bow;
  for (sp::WordId w : words) bow.words.emplace_back(w, 1.0 + static_cast<double>(rng() % 100) / 10.0);
  sp::normalise_l1(bow);
  return bow;
}

const sp::KeyframeDatabase& database_of(std::int64_t size) {
  static std::map<std::int64_t, sp::KeyframeDatabase> built;
  auto [it, inserted] = built.try_emplace(size);
  if (inserted) {
    std::mt19937_64 rng(3);
    for (std::int64_t k = 0; k < size; ++k) it->second.add(k, random_words(rng));
  }
  return it->second;
}

void BM_DatabaseQuery(benchmark::State& state) {
  const sp::KeyframeDatabase& database = database_of(state.range(0));
  std::mt19937_64 rng(4);
  const sp::BowVector query = random_words(rng);
  const auto neighbours = [](sp::KeyframeId k, std::size_t count) {
    std::vector<sp::KeyframeId> out;  // a chain of covisible keyframes, as along a route
    for (std::size_t i = 1; i <= count / 2; ++i) {
      out.push_back(k - static_cast<sp::KeyframeId>(i));
      out.push_back(k + static_cast<sp::KeyframeId>(i));
    }
    return out;
  };
  for (auto _ : state) benchmark::DoNotOptimize(database.query(query, neighbours, sp::PlaceQueryOptions{}).size());
}
BENCHMARK(BM_DatabaseQuery)->Arg(100)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
