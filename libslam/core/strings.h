#pragma once
// Small string helpers used for messages.
#include <cstdint>
#include <string>
#include <vector>

namespace sp {

// Levenshtein distance between a and b.
std::size_t edit_distance(const std::string& a, const std::string& b);

// The candidate closest to `word` when it is plausibly a typo of it (distance at most a third of its
// length, and at least 1 allowed), otherwise "".
std::string closest_match(const std::string& word, const std::vector<std::string>& candidates);

// "a, b, c"
std::string join(const std::vector<std::string>& items, const std::string& separator = ", ");

// A 64-bit value as 16 lower-case hex digits (checksums of vocabularies and maps).
std::string hex64(std::uint64_t value);

}  // namespace sp
