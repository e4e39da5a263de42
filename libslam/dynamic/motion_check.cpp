#include "dynamic/motion_check.h"

#include <algorithm>
#include <limits>
#include <map>
#include <utility>

#include <opencv2/imgproc.hpp>

#include "core/stopwatch.h"

namespace sp {

namespace {

// Least static first: a merged region is only as static as its least static part.
int staticness(RegionState state) {
  switch (state) {
    case RegionState::Moving:
      return 0;
    case RegionState::Untested:
      return 1;
    case RegionState::Static:
      return 2;
  }
  return 0;
}

// pixels[a][b]: pixels in region a of `current` and region b of `previous` (both 1-based labels).
std::vector<std::map<int, int>> overlaps(const MaskRegions& current, const MaskRegions& previous) {
  std::vector<std::map<int, int>> out(current.size());
  if (previous.labels.empty() || previous.labels.size() != current.labels.size()) return out;
  for (std::size_t a = 0; a < current.size(); ++a) {
    const cv::Rect box = current.boxes[a];
    for (int y = box.y; y < box.y + box.height; ++y) {
      const int* now = current.labels.ptr<int>(y);
      const int* before = previous.labels.ptr<int>(y);
      for (int x = box.x; x < box.x + box.width; ++x) {
        if (now[x] == static_cast<int>(a) + 1 && before[x] > 0) ++out[a][before[x] - 1];
      }
    }
  }
  return out;
}

// The instance whose mask covers most of region r (in the instance's own frame's pixels).
std::string region_label(const MaskRegions& regions, std::size_t r, const std::vector<Instance>& instances) {
  std::string best;
  int most = 0;
  const cv::Rect box = regions.boxes[r];
  for (const Instance& instance : instances) {
    if (instance.mask.size() != regions.labels.size()) continue;
    int count = 0;
    for (int y = box.y; y < box.y + box.height; ++y) {
      const int* label = regions.labels.ptr<int>(y);
      const unsigned char* inside = instance.mask.ptr<unsigned char>(y);
      for (int x = box.x; x < box.x + box.width; ++x) count += label[x] == static_cast<int>(r) + 1 && inside[x];
    }
    if (count > most) {
      most = count;
      best = instance.class_name;
    }
  }
  return best;
}

// The index of the nearest descriptor among `past`, or -1 when no match passes the thresholds.
int best_match(const unsigned char* descriptor, const std::vector<const unsigned char*>& past,
               const MotionCheckOptions& options) {
  int best = std::numeric_limits<int>::max(), second = best, index = -1;
  for (std::size_t j = 0; j < past.size(); ++j) {
    const int distance = descriptor_distance(descriptor, past[j]);
    if (distance < best) {
      second = best;
      best = distance;
      index = static_cast<int>(j);
    } else if (distance < second) {
      second = distance;
    }
  }
  if (index < 0 || best > options.max_descriptor_distance) return -1;
  if (second != std::numeric_limits<int>::max() && best >= options.ratio * second) return -1;
  return index;
}

}  // namespace

int MaskRegions::at(const cv::Point2f& pixel) const {
  const cv::Point p(cvRound(pixel.x), cvRound(pixel.y));
  if (labels.empty() || p.x < 0 || p.y < 0 || p.x >= labels.cols || p.y >= labels.rows) return -1;
  return labels.at<int>(p) - 1;
}

MaskRegions mask_regions(const cv::Mat& mask, int min_area) {
  MaskRegions out;
  if (mask.empty()) return out;
  cv::Mat components, stats, centroids;
  const int count = cv::connectedComponentsWithStats(mask != 0, components, stats, centroids, 8, CV_32S);
  std::vector<int> relabel(static_cast<std::size_t>(count), 0);
  for (int c = 1; c < count; ++c) {
    if (stats.at<int>(c, cv::CC_STAT_AREA) < min_area) continue;
    out.area.push_back(stats.at<int>(c, cv::CC_STAT_AREA));
    out.boxes.emplace_back(stats.at<int>(c, cv::CC_STAT_LEFT), stats.at<int>(c, cv::CC_STAT_TOP),
                           stats.at<int>(c, cv::CC_STAT_WIDTH), stats.at<int>(c, cv::CC_STAT_HEIGHT));
    relabel[static_cast<std::size_t>(c)] = static_cast<int>(out.area.size());
  }
  out.labels.create(mask.size(), CV_32S);
  for (int y = 0; y < mask.rows; ++y) {
    const int* in = components.ptr<int>(y);
    int* to = out.labels.ptr<int>(y);
    for (int x = 0; x < mask.cols; ++x) to[x] = relabel[static_cast<std::size_t>(in[x])];
  }
  return out;
}

const char* to_string(RegionState state) {
  switch (state) {
    case RegionState::Untested:
      return "untested";
    case RegionState::Static:
      return "static";
    case RegionState::Moving:
      return "moving";
  }
  return "?";
}

InstanceMotionCheck::InstanceMotionCheck(const MotionCheckOptions& options, const PinholeCamera& camera, double bf,
                                         std::vector<double> scales)
    : options_(options), camera_(camera), bf_(bf), scales_(std::move(scales)) {}

void InstanceMotionCheck::begin(std::size_t frame, const cv::Mat& mask, const std::vector<Instance>& instances) {
  frame_ = frame;
  previous_regions_ = std::move(regions_);
  previous_tracks_ = std::move(tracks_);
  regions_ = mask_regions(mask, options_.min_region_px);
  continue_tracks();
  for (std::size_t r = 0; r < regions_.size(); ++r) tracks_[r].label = region_label(regions_, r, instances);
}

// Each region continues the previous region it overlaps most (IoU); a previous region claimed by a
// larger overlap passes a copy of its state (not its attachments) to the others. A previous region
// continued by none but lying mostly inside a current one merged into it.
void InstanceMotionCheck::continue_tracks() {
  constexpr double kMergedShare = 0.5;  // of a previous region's pixels inside a current one
  const std::vector<std::map<int, int>> shared = overlaps(regions_, previous_regions_);
  tracks_.assign(regions_.size(), Track{});
  std::vector<std::pair<double, std::pair<std::size_t, int>>> pairs;  // IoU, (current, previous)
  for (std::size_t a = 0; a < regions_.size(); ++a) {
    for (const auto& [b, pixels] : shared[a]) {
      const double iou = static_cast<double>(pixels) /
                         (regions_.area[a] + previous_regions_.area[static_cast<std::size_t>(b)] - pixels);
      if (iou >= options_.min_track_overlap) pairs.push_back({iou, {a, b}});
    }
  }
  std::stable_sort(pairs.begin(), pairs.end(), [](const auto& x, const auto& y) { return x.first > y.first; });
  std::vector<bool> claimed(previous_tracks_.size(), false), continued(regions_.size(), false);
  for (const auto& [iou, link] : pairs) {
    const auto [a, b] = link;
    if (continued[a]) continue;
    Track& from = previous_tracks_[static_cast<std::size_t>(b)];
    tracks_[a] = claimed[static_cast<std::size_t>(b)]
                     ? Track{next_track_++, from.state, from.static_streak, from.moving_streak, {}, {}}
                     : std::move(from);
    continued[a] = claimed[static_cast<std::size_t>(b)] = true;
  }
  for (std::size_t a = 0; a < regions_.size(); ++a) {
    if (!continued[a]) tracks_[a].id = next_track_++;
  }
  for (std::size_t a = 0; a < regions_.size(); ++a) {
    for (const auto& [b, pixels] : shared[a]) {
      Track& from = previous_tracks_[static_cast<std::size_t>(b)];
      if (claimed[static_cast<std::size_t>(b)] ||
          pixels < kMergedShare * previous_regions_.area[static_cast<std::size_t>(b)]) {
        continue;
      }
      Track& to = tracks_[a];
      if (staticness(from.state) < staticness(to.state)) {
        to.state = from.state;
        to.static_streak = 0;
      }
      to.attached.insert(to.attached.end(), from.attached.begin(), from.attached.end());
      claimed[static_cast<std::size_t>(b)] = true;
    }
  }
}

bool InstanceMotionCheck::usable(int region) const {
  return region >= 0 && static_cast<std::size_t>(region) < tracks_.size() &&
         tracks_[static_cast<std::size_t>(region)].state == RegionState::Static;
}

void InstanceMotionCheck::attach(int region, KeyframeKeypoints keypoints) {
  if (region < 0 || static_cast<std::size_t>(region) >= tracks_.size()) return;
  tracks_[static_cast<std::size_t>(region)].attached.push_back(std::move(keypoints));
}

const InstanceMotionCheck::Past* InstanceMotionCheck::reference(int frames_back) const {
  const Past* best = nullptr;
  for (const Past& past : history_) {
    if (past.frame + static_cast<std::size_t>(frames_back) <= frame_) best = &past;
  }
  return best;
}

std::vector<InstanceMotionCheck::Agreement> InstanceMotionCheck::agreement(const Past* past, const SE3& T_cw,
                                                                           const FeatureSet& features,
                                                                           const DepthMeasurements& depth,
                                                                           const std::vector<int>& region_of) const {
  std::vector<Agreement> out(regions_.size());
  if (!past) return out;
  std::vector<const unsigned char*> descriptors;
  descriptors.reserve(past->features.size());
  for (const Observed& observed : past->features) descriptors.push_back(observed.descriptor);
  for (std::size_t i = 0; i < features.size(); ++i) {
    if (region_of[i] < 0 || !depth.has(i)) continue;
    const int j = best_match(features.descriptors.ptr(static_cast<int>(i)), descriptors, options_);
    if (j < 0) continue;
    Agreement& region = out[static_cast<std::size_t>(region_of[i])];
    ++region.matched;
    const Eigen::Vector3d p = T_cw * past->features[static_cast<std::size_t>(j)].X_w;
    if (p.z() <= 0.0) continue;
    const Eigen::Vector2d uv = camera_.project_undistorted(p);
    const double right = uv.x() - bf_ / p.z();
    const double sigma = scales_[static_cast<std::size_t>(features.keypoints[i].octave)];
    const double chi2 =
        ((uv - features.undistorted[i]).squaredNorm() + std::pow(right - depth.right_u[i], 2)) / (sigma * sigma);
    if (chi2 <= options_.max_chi2) ++region.consistent;
  }
  return out;
}

// Static evidence needs both references to agree (the long one shows slow drift that a few
// frames hide); either one disagreeing is moving evidence.
InstanceMotionCheck::Evidence InstanceMotionCheck::evidence(const Agreement& recent, const Agreement& long_ago) const {
  const auto share = [&](const Agreement& a) {
    return a.matched >= static_cast<std::size_t>(options_.min_matches)
               ? std::optional<double>(static_cast<double>(a.consistent) / static_cast<double>(a.matched))
               : std::nullopt;
  };
  const std::optional<double> now = share(recent), before = share(long_ago);
  if ((now && *now < options_.moving_share) || (before && *before < options_.moving_share)) return Evidence::Moving;
  const bool long_needed = options_.static_baseline_frames > options_.baseline_frames;
  if (now && *now >= options_.static_share && (!long_needed || (before && *before >= options_.static_share))) {
    return Evidence::Static;
  }
  return Evidence::None;
}

void InstanceMotionCheck::judge(Evidence evidence, Track& track, RegionJudgement& judgement,
                                CheckOutcome& outcome) const {
  if (evidence == Evidence::Static) {
    ++track.static_streak;
    track.moving_streak = 0;
    if (track.static_streak >= options_.confirm_frames) track.state = RegionState::Static;
  } else if (evidence == Evidence::Moving) {
    ++track.moving_streak;
    track.static_streak = 0;
    if (track.state != RegionState::Static || track.moving_streak >= options_.moving_frames) {
      if (track.state == RegionState::Static) {
        outcome.cull.insert(outcome.cull.end(), track.attached.begin(), track.attached.end());
        track.attached.clear();
      }
      track.state = RegionState::Moving;
    }
  }
  judgement.state = track.state;
}

CheckOutcome InstanceMotionCheck::finish(const std::optional<SE3>& T_cw, const FeatureSet& features,
                                         const DepthMeasurements& depth) {
  const Stopwatch time;
  CheckOutcome outcome;
  outcome.regions.resize(regions_.size());
  std::vector<int> region_of(features.size(), -1);
  for (std::size_t i = 0; i < features.size(); ++i) {
    region_of[i] = regions_.at(features.keypoints[i].pt);
    if (region_of[i] >= 0) ++outcome.regions[static_cast<std::size_t>(region_of[i])].features;
  }
  std::vector<Agreement> recent(regions_.size()), long_ago(regions_.size());
  if (T_cw) {
    const Past* near = reference(options_.baseline_frames);
    const Past* far = reference(options_.static_baseline_frames);
    recent = agreement(near, *T_cw, features, depth, region_of);
    if (far != near) long_ago = agreement(far, *T_cw, features, depth, region_of);
  }
  for (std::size_t r = 0; r < regions_.size(); ++r) {
    RegionJudgement& judgement = outcome.regions[r];
    Track& track = tracks_[r];
    judgement.track = track.id;
    judgement.label = track.label;
    judgement.area = regions_.area[r];
    judgement.used = track.state == RegionState::Static;
    judgement.matched = recent[r].matched;
    judgement.consistent = recent[r].consistent;
    judgement.matched_long = long_ago[r].matched;
    judgement.consistent_long = long_ago[r].consistent;
    judge(evidence(recent[r], long_ago[r]), track, judgement, outcome);
  }
  if (T_cw) remember(T_cw->inverse(), features, depth, region_of);
  outcome.milliseconds = time.milliseconds();
  return outcome;
}

void InstanceMotionCheck::remember(const SE3& T_wc, const FeatureSet& features, const DepthMeasurements& depth,
                                   const std::vector<int>& region_of) {
  Past past;
  past.frame = frame_;
  past.descriptors = features.descriptors.clone();
  for (std::size_t i = 0; i < features.size(); ++i) {
    if (region_of[i] < 0 || !depth.has(i)) continue;
    const Eigen::Vector3d X_c = camera_.unproject_undistorted(features.undistorted[i], depth.depth[i]);
    past.features.push_back({past.descriptors.ptr(static_cast<int>(i)), T_wc * X_c});
  }
  history_.push_back(std::move(past));
  const int kept = std::max(options_.baseline_frames, options_.static_baseline_frames) + 1;
  while (history_.size() > static_cast<std::size_t>(kept)) history_.pop_front();
}

}  // namespace sp
