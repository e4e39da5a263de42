#include "place/bow_vector.h"

#include <cmath>

namespace sp {

double score_l1(const BowVector& a, const BowVector& b) {
  double sum = 0.0;
  auto i = a.words.begin();
  auto j = b.words.begin();
  while (i != a.words.end() && j != b.words.end()) {
    if (i->first < j->first) {
      ++i;
    } else if (j->first < i->first) {
      ++j;
    } else {
      sum += std::fabs(i->second - j->second) - std::fabs(i->second) - std::fabs(j->second);
      ++i;
      ++j;
    }
  }
  return -sum / 2.0;
}

void normalise_l1(BowVector& v) {
  double norm = 0.0;
  for (const auto& entry : v.words) norm += std::fabs(entry.second);
  if (norm <= 0.0) return;
  for (auto& entry : v.words) entry.second /= norm;
}

}  // namespace sp
