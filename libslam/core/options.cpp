#include "core/options.h"

namespace sp {

namespace {
std::string number(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}
}  // namespace

std::string Spec::number_problem(double value) const {
  const bool below = min_ && (min_exclusive_ ? value <= *min_ : value < *min_);
  const bool above = max_ && (max_exclusive_ ? value >= *max_ : value > *max_);
  if (!below && !above) return "";
  if (min_ && max_) {
    return "a number in " + std::string(min_exclusive_ ? "(" : "[") + number(*min_) + ", " + number(*max_) +
           (max_exclusive_ ? ")" : "]");
  }
  if (min_) return std::string("a number ") + (min_exclusive_ ? "> " : ">= ") + number(*min_);
  return std::string("a number ") + (max_exclusive_ ? "< " : "<= ") + number(*max_);
}

}  // namespace sp
