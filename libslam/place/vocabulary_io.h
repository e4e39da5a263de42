#pragma once
// Vocabulary files in two formats (docs/formats.md, "Vocabulary files"):
// - DBoW2's text format, as ORB-SLAM2/3 ship it in ORBvoc.txt: a header line `k L scoring weighting`,
//   then one line per node after the root, in node-id order: `parent is_leaf d0 ... d31 weight`.
//   Users already have that file, so it loads as it is (~145 MB, ~1M words: a few seconds).
// - Stillpoint's binary format: a versioned header, the node table in fixed-size records and a
//   checksum, read in one pass (a 1M-word vocabulary in well under a second).
// Every reader checks what it reads and throws sp::Error naming the file (and line) and what was
// expected: a truncated, foreign, newer-version or corrupt file never gives a vocabulary.
#include <filesystem>

#include "place/vocabulary.h"

namespace sp {

enum class VocabularyFormat { DBoW2Text, Binary };

inline constexpr char kVocabularyMagic[8] = {'S', 'P', 'V', 'O', 'C', 'A', 'B', '\0'};
inline constexpr std::uint32_t kVocabularyFormatVersion = 1;

// By content: the binary magic, or else DBoW2 text.
VocabularyFormat detect_vocabulary_format(const std::filesystem::path& path);
// By name: `.txt` is DBoW2 text, anything else binary (for writing).
VocabularyFormat format_for_path(const std::filesystem::path& path);
const char* format_name(VocabularyFormat format);

Vocabulary load_vocabulary(const std::filesystem::path& path);  // either format, by content
void save_vocabulary(const Vocabulary& vocabulary, const std::filesystem::path& path, VocabularyFormat format);

Vocabulary read_dbow2_text(const std::filesystem::path& path);
void write_dbow2_text(const Vocabulary& vocabulary, const std::filesystem::path& path);
Vocabulary read_vocabulary_binary(const std::filesystem::path& path);
void write_vocabulary_binary(const Vocabulary& vocabulary, const std::filesystem::path& path);

}  // namespace sp
