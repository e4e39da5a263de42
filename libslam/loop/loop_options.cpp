#include "loop/loop_options.h"

namespace sp {

void LoopOptions::check(Issues& issues, const std::string& prefix) const {
  if (min_ransac_inliers > min_word_matches) {
    issues.add(key_path(prefix, "min_ransac_inliers"), std::to_string(min_ransac_inliers),
               "at most loop.min_word_matches (" + std::to_string(min_word_matches) +
                   "): RANSAC inliers are a subset of the word matches");
  }
}

}  // namespace sp
