#include "place/vocabulary_io.h"

#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

#include "core/error.h"
#include "io/trajectory.h"

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "binary vocabulary files are little-endian");

namespace sp {
namespace {

// ---- whole-file reads -------------------------------------------------------------------------

// ---- DBoW2 text ---------------------------------------------------------------------------------

class TextCursor {
 public:
  TextCursor(const std::filesystem::path& path, std::string_view text) : path_(path), text_(text) {}

  // The next non-empty line (without its end), or false at the end of the file.
  bool next_line() {
    while (position_ < text_.size()) {
      const std::size_t end = std::min(text_.find('\n', position_), text_.size());
      line_ = text_.substr(position_, end - position_);
      if (!line_.empty() && line_.back() == '\r') line_.remove_suffix(1);
      position_ = end + 1;
      ++line_number_;
      if (line_.find_first_not_of(" \t") != std::string_view::npos) return true;
    }
    return false;
  }

  template <class T>
  T number(const char* what) {
    skip_blanks();
    T value{};
    const char* begin = line_.data();
    const char* end = line_.data() + line_.size();
    const auto [stop, error] = std::from_chars(begin, end, value);
    if (error != std::errc() || (stop != end && *stop != ' ' && *stop != '\t')) {
      fail(std::string("expected ") + what + ", got '" + std::string(begin, std::min(end, begin + 24)) + "'");
    }
    line_.remove_prefix(static_cast<std::size_t>(stop - begin));
    return value;
  }

  void expect_end(const char* layout) {
    skip_blanks();
    if (!line_.empty()) fail(std::string("unexpected text after the last field (a line is `") + layout + "`)");
  }

  [[noreturn]] void fail(const std::string& message) const {
    throw Error(path_.string() + ":" + std::to_string(line_number_) + ": " + message);
  }

  std::size_t line_number() const { return line_number_; }

 private:
  void skip_blanks() {
    const std::size_t start = line_.find_first_not_of(" \t");
    line_.remove_prefix(start == std::string_view::npos ? line_.size() : start);
  }

  const std::filesystem::path& path_;
  std::string_view text_;
  std::string_view line_;
  std::size_t position_ = 0;
  std::size_t line_number_ = 0;
};

constexpr const char* kHeaderLayout = "k L scoring weighting";
constexpr const char* kNodeLayout = "parent is_leaf d0 ... d31 weight";

struct TextHeader {
  int branching = 0, levels = 0;
  Weighting weighting = Weighting::TfIdf;
  Scoring scoring = Scoring::L1;
};

// DBoW2's scoring names, for the message when a file uses one we do not compute.
const char* dbow2_scoring_name(int value) {
  static const char* names[] = {"L1_NORM", "L2_NORM", "CHI_SQUARE", "KL", "BHATTACHARYYA", "DOT_PRODUCT"};
  return value >= 0 && value < 6 ? names[value] : "unknown";
}

TextHeader read_text_header(TextCursor& cursor) {
  if (!cursor.next_line()) cursor.fail("empty file: expected a DBoW2 vocabulary (first line `k L scoring weighting`)");
  TextHeader header;
  header.branching = cursor.number<int>(
      "a vocabulary: neither a Stillpoint binary one (no SPVOCAB magic) nor DBoW2 text (its first line is "
      "`k L scoring weighting`)");
  header.levels = cursor.number<int>("the depth L");
  const int scoring = cursor.number<int>("the scoring type");
  const int weighting = cursor.number<int>("the weighting type");
  cursor.expect_end(kHeaderLayout);
  if (scoring != static_cast<int>(Scoring::L1)) {
    cursor.fail("scoring " + std::to_string(scoring) + " (DBoW2 " + dbow2_scoring_name(scoring) +
                ") is not supported: Stillpoint scores with L1 (0, L1_NORM), as ORB-SLAM's ORBvoc.txt does");
  }
  if (weighting < 0 || weighting > static_cast<int>(Weighting::Binary)) {
    cursor.fail("weighting " + std::to_string(weighting) + ", expected 0 (TF_IDF), 1 (TF), 2 (IDF) or 3 (BINARY)");
  }
  header.weighting = static_cast<Weighting>(weighting);
  return header;
}

VocabularyNode read_text_node(TextCursor& cursor, std::size_t id) {
  VocabularyNode node;
  const long long parent =
      cursor.number<long long>("the parent node id (a line is `parent is_leaf d0 ... d31 weight`)");
  if (parent < 0 || static_cast<std::size_t>(parent) >= id) {
    cursor.fail("node " + std::to_string(id) + " has parent " + std::to_string(parent) +
                ", expected the id of a node listed before it (0 is the root)");
  }
  node.parent = static_cast<NodeId>(parent);
  const int leaf = cursor.number<int>("is_leaf (0 or 1)");
  if (leaf != 0 && leaf != 1) cursor.fail("is_leaf is " + std::to_string(leaf) + ", expected 0 or 1");
  node.leaf = leaf == 1;
  std::uint8_t bytes[kDescriptorBytes];
  for (int b = 0; b < kDescriptorBytes; ++b) {
    const int value = cursor.number<int>("a descriptor byte (32 of them, 0 to 255)");
    if (value < 0 || value > 255)
      cursor.fail("descriptor byte " + std::to_string(b) + " is " + std::to_string(value) + ", expected 0 to 255");
    bytes[b] = static_cast<std::uint8_t>(value);
  }
  node.descriptor = pack_descriptor(bytes);
  node.weight = cursor.number<double>("the node weight after the 32 descriptor bytes");
  if (!std::isfinite(node.weight) || node.weight < 0.0) cursor.fail("weight is not a finite number >= 0");
  cursor.expect_end(kNodeLayout);
  return node;
}

// ---- binary -------------------------------------------------------------------------------------

constexpr std::size_t kHeaderBytes = 48;
constexpr std::size_t kRecordBytes = 48;
constexpr std::size_t kChecksumBytes = 8;
constexpr std::uint32_t kLeafFlag = 1;

template <class T>
void put(std::string& out, T value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  out.append(bytes, sizeof(T));
}

template <class T>
T get(const char* data) {
  T value;
  std::memcpy(&value, data, sizeof(T));
  return value;
}

std::string binary_header(const Vocabulary& vocabulary) {
  std::string out(kVocabularyMagic, sizeof kVocabularyMagic);
  put<std::uint32_t>(out, kVocabularyFormatVersion);
  put<std::uint32_t>(out, static_cast<std::uint32_t>(vocabulary.branching()));
  put<std::uint32_t>(out, static_cast<std::uint32_t>(vocabulary.levels()));
  put<std::uint32_t>(out, static_cast<std::uint32_t>(vocabulary.weighting()));
  put<std::uint32_t>(out, static_cast<std::uint32_t>(vocabulary.scoring()));
  put<std::uint32_t>(out, kDescriptorBits);
  put<std::uint64_t>(out, vocabulary.node_count());
  put<std::uint64_t>(out, vocabulary.word_count());
  return out;
}

struct BinaryHeader {
  std::uint32_t version, branching, levels, weighting, scoring, bits;
  std::uint64_t nodes, words;
};

BinaryHeader read_binary_header(const std::filesystem::path& path, const std::string& data) {
  if (data.size() < sizeof kVocabularyMagic ||
      std::memcmp(data.data(), kVocabularyMagic, sizeof kVocabularyMagic) != 0) {
    throw Error(path.string() + ": not a Stillpoint binary vocabulary (it does not start with SPVOCAB)");
  }
  if (data.size() < kHeaderBytes) {
    throw Error(path.string() + ": truncated: " + std::to_string(data.size()) + " bytes, shorter than the " +
                std::to_string(kHeaderBytes) + "-byte header");
  }
  const char* p = data.data() + sizeof kVocabularyMagic;
  BinaryHeader h{get<std::uint32_t>(p),      get<std::uint32_t>(p + 4),  get<std::uint32_t>(p + 8),
                 get<std::uint32_t>(p + 12), get<std::uint32_t>(p + 16), get<std::uint32_t>(p + 20),
                 get<std::uint64_t>(p + 24), get<std::uint64_t>(p + 32)};
  if (h.version > kVocabularyFormatVersion) {
    throw Error(path.string() + ": written in vocabulary format version " + std::to_string(h.version) +
                ", newer than this build reads (" + std::to_string(kVocabularyFormatVersion) + "); update Stillpoint");
  }
  if (h.version == 0) throw Error(path.string() + ": vocabulary format version 0 is not a valid version");
  if (h.bits != static_cast<std::uint32_t>(kDescriptorBits)) {
    throw Error(path.string() + ": descriptors of " + std::to_string(h.bits) + " bits, expected " +
                std::to_string(kDescriptorBits) + " (ORB)");
  }
  if (h.scoring != static_cast<std::uint32_t>(Scoring::L1)) {
    throw Error(path.string() + ": scoring " + std::to_string(h.scoring) + ", expected 0 (L1)");
  }
  if (h.weighting > static_cast<std::uint32_t>(Weighting::Binary)) {
    throw Error(path.string() + ": weighting " + std::to_string(h.weighting) + ", expected 0 to 3");
  }
  const std::uint64_t max_nodes = (data.size() - kHeaderBytes) / kRecordBytes;
  if (h.nodes > max_nodes || data.size() != kHeaderBytes + h.nodes * kRecordBytes + kChecksumBytes) {
    throw Error(path.string() + ": truncated or damaged: " + std::to_string(data.size()) +
                " bytes, but a vocabulary of " + std::to_string(h.nodes) + " nodes takes " +
                std::to_string(kHeaderBytes + h.nodes * kRecordBytes + kChecksumBytes));
  }
  return h;
}

}  // namespace

const char* format_name(VocabularyFormat format) {
  return format == VocabularyFormat::Binary ? "stillpoint binary" : "DBoW2 text";
}

VocabularyFormat format_for_path(const std::filesystem::path& path) {
  return path.extension() == ".txt" ? VocabularyFormat::DBoW2Text : VocabularyFormat::Binary;
}

VocabularyFormat detect_vocabulary_format(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path.string() + ": no such vocabulary file (or it cannot be read)");
  char magic[sizeof kVocabularyMagic] = {};
  in.read(magic, sizeof magic);
  const bool binary = in.gcount() == sizeof magic && std::memcmp(magic, kVocabularyMagic, sizeof magic) == 0;
  return binary ? VocabularyFormat::Binary : VocabularyFormat::DBoW2Text;
}

Vocabulary load_vocabulary(const std::filesystem::path& path) {
  return detect_vocabulary_format(path) == VocabularyFormat::Binary ? read_vocabulary_binary(path)
                                                                    : read_dbow2_text(path);
}

void save_vocabulary(const Vocabulary& vocabulary, const std::filesystem::path& path, VocabularyFormat format) {
  if (format == VocabularyFormat::Binary) {
    write_vocabulary_binary(vocabulary, path);
  } else {
    write_dbow2_text(vocabulary, path);
  }
}

Vocabulary read_dbow2_text(const std::filesystem::path& path) {
  const std::string text = read_file_bytes(path, "vocabulary file");
  if (text.find('\0') != std::string::npos) {
    throw Error(path.string() + ": not a DBoW2 text vocabulary (it holds binary data) nor a Stillpoint binary one");
  }
  TextCursor cursor(path, text);
  const TextHeader header = read_text_header(cursor);
  std::vector<VocabularyNode> nodes(1);  // the root is implicit in the file
  nodes.reserve(text.size() / 100);
  while (cursor.next_line()) nodes.push_back(read_text_node(cursor, nodes.size()));
  try {
    return Vocabulary(header.branching, header.levels, header.weighting, header.scoring, std::move(nodes));
  } catch (const Error& e) {
    throw Error(path.string() + ": " + e.what());
  }
}

void write_dbow2_text(const Vocabulary& vocabulary, const std::filesystem::path& path) {
  std::string out = std::to_string(vocabulary.branching()) + " " + std::to_string(vocabulary.levels()) + "  " +
                    std::to_string(static_cast<int>(vocabulary.scoring())) + " " +
                    std::to_string(static_cast<int>(vocabulary.weighting())) + "\n";
  out.reserve(vocabulary.node_count() * 140);
  char number[32];
  const auto& nodes = vocabulary.nodes();
  for (std::size_t i = 1; i < nodes.size(); ++i) {
    out += std::to_string(nodes[i].parent);
    out += nodes[i].leaf ? " 1" : " 0";
    std::uint8_t bytes[kDescriptorBytes];
    unpack_descriptor(nodes[i].descriptor, bytes);
    for (std::uint8_t b : bytes) {
      out += ' ';
      out += std::to_string(b);
    }
    // Shortest text that reads back to the same double: text -> vocabulary -> text is exact.
    const auto result = std::to_chars(number, number + sizeof number, nodes[i].weight);
    out += ' ';
    out.append(number, result.ptr);
    out += '\n';
  }
  write_file_atomically(path, out);
}

Vocabulary read_vocabulary_binary(const std::filesystem::path& path) {
  const std::string data = read_file_bytes(path, "vocabulary file");
  const BinaryHeader header = read_binary_header(path, data);
  std::vector<VocabularyNode> nodes(static_cast<std::size_t>(header.nodes));
  const char* record = data.data() + kHeaderBytes;
  for (VocabularyNode& node : nodes) {
    node.parent = get<std::uint32_t>(record);
    node.leaf = (get<std::uint32_t>(record + 4) & kLeafFlag) != 0;
    std::memcpy(node.descriptor.data(), record + 8, kDescriptorBytes);
    node.weight = get<double>(record + 8 + kDescriptorBytes);
    record += kRecordBytes;
  }
  const std::uint64_t stored = get<std::uint64_t>(record);
  const Weighting weighting = static_cast<Weighting>(header.weighting);
  const std::uint64_t computed = vocabulary_checksum(static_cast<int>(header.branching),
                                                     static_cast<int>(header.levels), weighting, Scoring::L1, nodes);
  if (stored != computed) {
    throw Error(path.string() + ": corrupt: its checksum does not match its content (damaged in transfer or on disk?)");
  }
  try {
    Vocabulary vocabulary(static_cast<int>(header.branching), static_cast<int>(header.levels), weighting, Scoring::L1,
                          std::move(nodes));
    if (vocabulary.word_count() != header.words) {
      throw Error("the header says " + std::to_string(header.words) + " words, the node table has " +
                  std::to_string(vocabulary.word_count()));
    }
    return vocabulary;
  } catch (const Error& e) {
    throw Error(path.string() + ": " + e.what());
  }
}

void write_vocabulary_binary(const Vocabulary& vocabulary, const std::filesystem::path& path) {
  std::string out = binary_header(vocabulary);
  out.reserve(kHeaderBytes + vocabulary.node_count() * kRecordBytes + kChecksumBytes);
  for (const VocabularyNode& node : vocabulary.nodes()) {
    put<std::uint32_t>(out, node.parent);
    put<std::uint32_t>(out, node.leaf ? kLeafFlag : 0U);
    std::uint8_t bytes[kDescriptorBytes];
    unpack_descriptor(node.descriptor, bytes);
    out.append(reinterpret_cast<const char*>(bytes), kDescriptorBytes);
    put<double>(out, node.weight);
  }
  put<std::uint64_t>(out, vocabulary.checksum());
  write_file_atomically(path, out);
}

}  // namespace sp
