// stillpoint-vocab: train, convert and describe bag-of-words vocabularies (libslam/place).
//   train    descriptors of datasets (read and masked as a SLAM run does) and image folders -> a tree
//   convert  DBoW2 text (ORBvoc.txt) <-> Stillpoint binary
//   info     k, L, words, weighting, scoring, checksum and load time
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cstdio>

#include "core/error.h"
#include "core/stopwatch.h"
#include "core/strings.h"
#include "guarded_main.h"
#include "io/trajectory.h"
#include "place/vocabulary_io.h"
#include "place/vocabulary_training.h"
#include "system/config.h"
#include "system/place_retrieval.h"
#include "system/vocabulary_data.h"

namespace {

struct TrainArguments {
  std::string out;
  std::string config;
  std::vector<std::string> overrides;
  std::vector<std::string> datasets;
  std::vector<std::string> image_folders;
  std::string sources;
  std::size_t every = 1;
  std::size_t max_per_source = SIZE_MAX;
  sp::VocabularyTrainingOptions training;
  std::string weighting = "tf-idf";
};

struct RetrievalArguments {
  std::string vocabulary, config, database, queries, out;
  std::vector<std::string> overrides;
  std::size_t keyframe_every = 10;
  std::size_t query_every = 1;
};

struct ConvertArguments {
  std::string in, out, to;
};

const std::map<std::string, sp::Weighting> kWeightings{{"tf-idf", sp::Weighting::TfIdf},
                                                       {"tf", sp::Weighting::Tf},
                                                       {"idf", sp::Weighting::Idf},
                                                       {"binary", sp::Weighting::Binary}};

void print_description(const sp::Vocabulary& vocabulary) {
  std::printf(
      "k:          %d\nL:          %d\nnodes:      %zu\nwords:      %zu\nweighting:  %s\nscoring:    %s\n"
      "checksum:   %s\n",
      vocabulary.branching(), vocabulary.levels(), vocabulary.node_count(), vocabulary.word_count(),
      sp::weighting_name(vocabulary.weighting()), sp::scoring_name(vocabulary.scoring()),
      sp::hex64(vocabulary.checksum()).c_str());
}

std::vector<sp::VocabularySource> training_sources(const TrainArguments& args) {
  if (args.datasets.empty() && args.image_folders.empty() && args.sources.empty()) {
    throw sp::Error("train: give at least one --dataset, --images folder or --sources file");
  }
  if (!args.datasets.empty() && args.config.empty()) {
    throw sp::Error("train: --dataset needs --config (how the dataset is read, its camera and its masks)");
  }
  const sp::SlamConfig config = args.config.empty() ? sp::SlamConfig{} : sp::load_config(args.config, args.overrides);
  std::vector<sp::VocabularySource> sources =
      args.sources.empty() ? std::vector<sp::VocabularySource>{} : sp::read_vocabulary_sources(args.sources);
  const auto add = [&](bool is_dataset, const std::string& path) {
    sp::VocabularySource source;
    (is_dataset ? source.dataset : source.images) = path;
    source.config = config;
    source.every = args.every;
    source.max_images = args.max_per_source;
    sources.push_back(std::move(source));
  };
  for (const auto& d : args.datasets) add(true, d);
  for (const auto& f : args.image_folders) add(false, f);
  return sources;
}

int train(const TrainArguments& args) {
  const std::vector<sp::VocabularySource> sources = training_sources(args);
  const sp::Stopwatch collect_time;
  const sp::VocabularyData data = sp::collect_vocabulary_data(sources, args.training.threads);
  spdlog::info("{} images, {} descriptors ({} FAST corners masked) in {:.1f} s", data.descriptors.size(), data.features,
               data.masked_corners, collect_time.seconds());
  sp::VocabularyTrainingOptions training = args.training;
  training.weighting = kWeightings.at(args.weighting);
  const sp::Stopwatch train_time;
  const sp::Vocabulary vocabulary = sp::train_vocabulary(data.descriptors, training);
  spdlog::info("trained in {:.1f} s", train_time.seconds());
  sp::save_vocabulary(vocabulary, args.out, sp::format_for_path(args.out));
  std::printf("images:     %zu\ndescriptors: %zu\n", data.descriptors.size(), data.features);
  print_description(vocabulary);
  std::printf("written:    %s (%s)\n", args.out.c_str(), sp::format_name(sp::format_for_path(args.out)));
  return 0;
}

sp::VocabularySource dataset_source(const sp::SlamConfig& config, const std::string& dataset, std::size_t every) {
  sp::VocabularySource source;
  source.dataset = dataset;
  source.config = config;
  source.every = every;
  return source;
}

int retrieval(const RetrievalArguments& args) {
  const sp::Vocabulary vocabulary = sp::load_vocabulary(args.vocabulary);
  const sp::SlamConfig config = sp::load_config(args.config, args.overrides);
  const sp::VocabularyData database =
      sp::collect_vocabulary_data({dataset_source(config, args.database, args.keyframe_every)}, 0);
  const sp::VocabularyData queries = sp::collect_vocabulary_data(
      {dataset_source(config, args.queries.empty() ? args.database : args.queries, args.query_every)}, 0);
  const sp::RetrievalResult result = sp::evaluate_retrieval(vocabulary, database, queries);
  nlohmann::ordered_json out{{"format", "stillpoint-retrieval"},
                             {"version", 1},
                             {"vocabulary", args.vocabulary},
                             {"checksum", sp::hex64(vocabulary.checksum())},
                             {"words", vocabulary.word_count()},
                             {"database_dataset", args.database},
                             {"query_dataset", args.queries.empty() ? args.database : args.queries},
                             {"database", result.database},
                             {"median_query_ms", result.median_query_ms}};
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  for (const sp::RetrievalQuery& q : result.queries) {
    list.push_back({{"frame", q.frame}, {"best", q.best}, {"score", q.score}, {"second", q.second}});
  }
  out["queries"] = list;
  sp::write_file_atomically(args.out, out.dump(1) + "\n");
  std::printf("database: %zu frames, queries: %zu, median query %.2f ms\nwritten:  %s\n", result.database.size(),
              result.queries.size(), result.median_query_ms, args.out.c_str());
  return 0;
}

int convert(const ConvertArguments& args) {
  const sp::VocabularyFormat format = args.to.empty()     ? sp::format_for_path(args.out)
                                      : args.to == "text" ? sp::VocabularyFormat::DBoW2Text
                                                          : sp::VocabularyFormat::Binary;
  const sp::Vocabulary vocabulary = sp::load_vocabulary(args.in);
  sp::save_vocabulary(vocabulary, args.out, format);
  std::printf("%s (%s) -> %s (%s), %zu words, checksum %s\n", args.in.c_str(),
              sp::format_name(sp::detect_vocabulary_format(args.in)), args.out.c_str(), sp::format_name(format),
              vocabulary.word_count(), sp::hex64(vocabulary.checksum()).c_str());
  return 0;
}

int info(const std::string& path) {
  const sp::Stopwatch load_time;
  const sp::Vocabulary vocabulary = sp::load_vocabulary(path);
  const double milliseconds = load_time.milliseconds();
  std::printf("file:       %s\nformat:     %s\n", path.c_str(), sp::format_name(sp::detect_vocabulary_format(path)));
  print_description(vocabulary);
  std::printf("load time:  %.0f ms\n", milliseconds);
  return 0;
}

void add_train(CLI::App& app, TrainArguments& args) {
  CLI::App* train = app.add_subcommand("train", "train a vocabulary from datasets and image folders");
  train->add_option("--out", args.out, "vocabulary file to write: .txt is DBoW2 text, anything else binary")
      ->required();
  train->add_option("--dataset", args.datasets,
                    "dataset folder, read (and masked: no words from people) as the --config says; repeatable");
  train->add_option("--images", args.image_folders, "folder of image files, unmasked; repeatable");
  train->add_option("--sources", args.sources,
                    "YAML list of sources, each with its own config, overrides and step (see docs/formats.md)");
  train->add_option("--config", args.config,
                    "run configuration: dataset reading, camera, `orb` and `dynamic` sections");
  train->add_option("--set", args.overrides, "override a config value, KEY=VALUE; repeatable");
  train->add_option("--every", args.every, "use every Nth frame or image of each --dataset / --images source (1)")
      ->check(sp::app::at_least(1));
  train
      ->add_option("--max-images", args.max_per_source,
                   "at most N frames or images of each --dataset / --images source")
      ->check(sp::app::at_least(1));
  train->add_option("--k", args.training.branching, "branching factor (10, as ORBvoc.txt)")->check(CLI::Range(2, 1000));
  train->add_option("--levels", args.training.levels, "depth L (6, as ORBvoc.txt: up to k^L words)")
      ->check(CLI::Range(1, 16));
  train->add_option("--weighting", args.weighting, "tf-idf (default), tf, idf or binary")
      ->check(CLI::IsMember({"tf-idf", "tf", "idf", "binary"}));
  train->add_option("--seed", args.training.seed, "seed of the k-means++ seeding (1): same seed, same file");
  train->add_option("--threads", args.training.threads, "threads for extraction and clustering (0: all cores)")
      ->check(sp::app::at_least(0));
}

void add_retrieval(CLI::App& app, RetrievalArguments& args) {
  CLI::App* command = app.add_subcommand(
      "retrieval",
      "how well a vocabulary finds places: every Nth frame of a dataset as the database, each query's best match");
  command->add_option("--vocabulary", args.vocabulary, "vocabulary file (either format)")->required();
  command->add_option("--config", args.config, "run configuration of the datasets (camera, orb, dynamic sections)")
      ->required();
  command->add_option("--set", args.overrides, "override a config value, KEY=VALUE; repeatable");
  command->add_option("--database", args.database, "dataset whose every --keyframe-every-th frame is in the database")
      ->required();
  command->add_option("--queries", args.queries, "dataset whose frames are queried (default: the database dataset)");
  command->add_option("--keyframe-every", args.keyframe_every, "database: every Nth frame (10)")
      ->check(sp::app::at_least(1));
  command->add_option("--query-every", args.query_every, "queries: every Nth frame (1)")->check(sp::app::at_least(1));
  command->add_option("--out", args.out, "JSON file: the database frames and each query's best match and score")
      ->required();
}

}  // namespace

// The option definitions (CLI11) throw only for a programming error in them; everything that runs
// is inside guarded_main, which turns every exception into a message and an exit code.
int main(int argc, char** argv) {  // NOLINT(bugprone-exception-escape)
  CLI::App app{"Stillpoint vocabularies: train, convert (DBoW2 text <-> binary) and describe"};
  app.require_subcommand(1);
  TrainArguments train_args;
  add_train(app, train_args);
  ConvertArguments convert_args;
  CLI::App* convert_cmd = app.add_subcommand("convert", "convert between DBoW2 text (ORBvoc.txt) and binary");
  convert_cmd->add_option("in", convert_args.in, "vocabulary to read (either format)")->required();
  convert_cmd->add_option("out", convert_args.out, "file to write")->required();
  convert_cmd->add_option("--to", convert_args.to, "text or binary (default: by the name: .txt is text)")
      ->check(CLI::IsMember({"text", "binary"}));
  RetrievalArguments retrieval_args;
  add_retrieval(app, retrieval_args);
  std::string info_path;
  CLI::App* info_cmd = app.add_subcommand("info", "print k, L, words, weighting, scoring, checksum and load time");
  info_cmd->add_option("file", info_path, "vocabulary file (either format)")->required();
  std::string log_level = "info";
  sp::app::add_log_level_option(app, log_level);
  return sp::app::guarded_main("stillpoint-vocab", app, argc, argv, [&] {
    sp::app::set_log_level(log_level);
    if (app.got_subcommand("train")) return train(train_args);
    if (app.got_subcommand("convert")) return convert(convert_args);
    if (app.got_subcommand("retrieval")) return retrieval(retrieval_args);
    return info(info_path);
  });
}
