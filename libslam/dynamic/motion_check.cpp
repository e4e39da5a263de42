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
  const int s = regions.scale;
  for (const Instance& instance : instances) {
    if (instance.mask.rows < regions.labels.rows * s || instance.mask.cols < regions.labels.cols * s) continue;
    int count = 0;
    for (int y = box.y; y < box.y + box.height; ++y) {
      const int* label = regions.labels.ptr<int>(y);
      const unsigned char* inside = instance.mask.ptr<unsigned char>(y * s);
      for (int x = box.x; x < box.x + box.width; ++x) count += label[x] == static_cast<int>(r) + 1 && inside[x * s];
    }
    if (count > most) {
      most = count;
      best = instance.class_name;
    }
  }
  return best;
}

}  // namespace

int MaskRegions::at(const cv::Point2f& pixel) const {
  // Label pixel x holds image pixel scale * x (nearest-neighbour downscaling) and stands for the
  // image pixels scale * x .. scale * x + scale - 1.
  const int x = cvRound(pixel.x), y = cvRound(pixel.y);
  if (x < 0 || y < 0) return -1;
  const cv::Point p(x / scale, y / scale);
  if (labels.empty() || p.x < 0 || p.y < 0 || p.x >= labels.cols || p.y >= labels.rows) return -1;
  return labels.at<int>(p) - 1;
}

cv::Rect MaskRegions::box(std::size_t r) const {
  const cv::Rect b = boxes[r];
  return {b.x * scale, b.y * scale, b.width * scale, b.height * scale};
}

MaskRegions mask_regions(const cv::Mat& mask, int min_area, int scale) {
  MaskRegions out;
  out.scale = std::max(scale, 1);
  if (mask.empty()) return out;
  cv::Mat small = mask;
  if (out.scale > 1) {
    cv::resize(mask, small, cv::Size((mask.cols + out.scale - 1) / out.scale, (mask.rows + out.scale - 1) / out.scale),
               0, 0, cv::INTER_NEAREST);
  }
  cv::Mat components, stats, centroids;
  const int count = cv::connectedComponentsWithStats(small, components, stats, centroids, 8, CV_32S);  // non-zero: set
  std::vector<int> relabel(static_cast<std::size_t>(count), 0);
  for (int c = 1; c < count; ++c) {
    const int cells = stats.at<int>(c, cv::CC_STAT_AREA);
    if (cells * out.scale * out.scale < min_area) continue;
    out.cells.push_back(cells);
    out.area.push_back(cells * out.scale * out.scale);
    out.boxes.emplace_back(stats.at<int>(c, cv::CC_STAT_LEFT), stats.at<int>(c, cv::CC_STAT_TOP),
                           stats.at<int>(c, cv::CC_STAT_WIDTH), stats.at<int>(c, cv::CC_STAT_HEIGHT));
    relabel[static_cast<std::size_t>(c)] = static_cast<int>(out.area.size());
  }
  if (static_cast<int>(out.area.size()) == count - 1) {  // no component too small: the labels as they are
    out.labels = components;
    return out;
  }
  out.labels.create(small.size(), CV_32S);
  for (int y = 0; y < small.rows; ++y) {
    const int* in = components.ptr<int>(y);
    int* to = out.labels.ptr<int>(y);
    for (int x = 0; x < small.cols; ++x) to[x] = relabel[static_cast<std::size_t>(in[x])];
  }
  return out;
}

MaskRegions instance_regions(const cv::Mat& mask, const std::vector<Instance>& instances, int grow_px, int min_area,
                             int scale) {
  MaskRegions out;
  out.scale = std::max(scale, 1);
  if (mask.empty()) return out;
  const cv::Size small((mask.cols + out.scale - 1) / out.scale, (mask.rows + out.scale - 1) / out.scale);
  cv::Mat masked;
  cv::resize(mask, masked, small, 0, 0, cv::INTER_NEAREST);
  const int radius = (grow_px + out.scale - 1) / out.scale + 1;  // in label pixels, rounded up
  const cv::Mat disc = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * radius + 1, 2 * radius + 1));
  cv::Mat labels = cv::Mat::zeros(small, CV_32S);
  for (const Instance& instance : instances) {
    if (instance.mask.size() != mask.size()) continue;
    cv::Mat own;
    cv::resize(instance.mask, own, small, 0, 0, cv::INTER_NEAREST);
    cv::dilate(own, own, disc);
    const int cells = cv::countNonZero(own & masked & (labels == 0));
    if (cells * out.scale * out.scale < min_area) continue;
    const int label = static_cast<int>(out.area.size()) + 1;
    labels.setTo(label, own & masked & (labels == 0));
    out.cells.push_back(cells);
    out.area.push_back(cells * out.scale * out.scale);
    out.boxes.push_back(cv::boundingRect(labels == label));
  }
  out.labels = labels;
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
                                         int dilation_px)
    : options_(options), camera_(camera), bf_(bf), dilation_px_(dilation_px) {}

void InstanceMotionCheck::begin(std::size_t frame, const cv::Mat& mask, const std::vector<Instance>& instances,
                                bool own) {
  const Stopwatch time;
  frame_ = frame;
  previous_regions_ = std::move(regions_);
  previous_tracks_ = std::move(tracks_);
  regions_ = own && !instances.empty() ? instance_regions(mask, instances, dilation_px_, options_.min_region_px)
                                       : mask_regions(mask, options_.min_region_px);
  continue_tracks();
  for (std::size_t r = 0; r < regions_.size(); ++r) tracks_[r].label = region_label(regions_, r, instances);
  begin_ms_ = time.milliseconds();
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
                         (regions_.cells[a] + previous_regions_.cells[static_cast<std::size_t>(b)] - pixels);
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
          pixels < kMergedShare * previous_regions_.cells[static_cast<std::size_t>(b)]) {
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

// This frame's features (inside and outside the mask) in cells of the undistorted image.
struct InstanceMotionCheck::Current {
  static constexpr int kCell = 16;  // [px]
  struct Entry {
    Eigen::Vector2d uv;
    double right_u = -1.0;
    int level = 0;
    const unsigned char* descriptor = nullptr;
  };
  int columns = 0, rows = 0;
  std::vector<std::vector<Entry>> cells;
  Current(cv::Size image, const std::vector<std::pair<const FeatureSet*, const DepthMeasurements*>>& sets)
      : columns(image.width / kCell + 1),
        rows(image.height / kCell + 1),
        cells(static_cast<std::size_t>(columns * rows)) {
    for (const auto& [features, depth] : sets) {
      for (std::size_t i = 0; i < features->size(); ++i) {
        const Eigen::Vector2d& uv = features->undistorted[i];
        const double right = depth->has(i) ? depth->right_u[i] : -1.0;
        if (auto* cell = at(uv)) {
          cell->push_back({uv, right, features->keypoints[i].octave, features->descriptors.ptr(static_cast<int>(i))});
        }
      }
    }
  }
  std::vector<Entry>* at(const Eigen::Vector2d& uv) {
    const int cx = static_cast<int>(uv.x()) / kCell, cy = static_cast<int>(uv.y()) / kCell;
    if (uv.x() < 0 || uv.y() < 0 || cx >= columns || cy >= rows) return nullptr;
    return &cells[static_cast<std::size_t>(cy * columns + cx)];
  }
};

// Whether `point` is seen again where a still point would be: a feature of a neighbouring level
// within the gate of its predicted measurement (u, v and, with depth, u_R) and within the
// descriptor distance. `projected`: it falls inside the image in front of the camera.
bool InstanceMotionCheck::found(const Observed& point, const SE3& T_cw, const Current& current, bool& projected) const {
  const Eigen::Vector3d p = T_cw * point.X_w;
  projected = false;
  if (p.z() <= 0.0) return false;
  const Eigen::Vector2d uv = camera_.project_undistorted(p);
  if (uv.x() < 0 || uv.y() < 0 || uv.x() >= camera_.width() || uv.y() >= camera_.height()) return false;
  projected = true;
  const double right = uv.x() - bf_ / p.z();
  const double radius = options_.gate_px;
  const int x0 = std::max(0, static_cast<int>((uv.x() - radius) / Current::kCell));
  const int x1 = std::min(current.columns - 1, static_cast<int>((uv.x() + radius) / Current::kCell));
  const int y0 = std::max(0, static_cast<int>((uv.y() - radius) / Current::kCell));
  const int y1 = std::min(current.rows - 1, static_cast<int>((uv.y() + radius) / Current::kCell));
  for (int cy = y0; cy <= y1; ++cy) {
    for (int cx = x0; cx <= x1; ++cx) {
      for (const Current::Entry& entry : current.cells[static_cast<std::size_t>(cy * current.columns + cx)]) {
        if (std::abs(entry.level - point.level) > 1) continue;
        double chi2 = (entry.uv - uv).squaredNorm();
        if (entry.right_u >= 0.0) chi2 += (entry.right_u - right) * (entry.right_u - right);
        if (chi2 > radius * radius) continue;
        if (descriptor_distance(entry.descriptor, point.descriptor) <= options_.max_descriptor_distance) return true;
      }
    }
  }
  return false;
}

std::vector<InstanceMotionCheck::Agreement> InstanceMotionCheck::agreement(const Past* past, const SE3& T_cw,
                                                                           const Current& current) const {
  std::vector<Agreement> out(regions_.size() + 1);
  if (!past) return out;
  std::map<std::int64_t, std::size_t> region_of_track;
  for (std::size_t r = 0; r < tracks_.size(); ++r) region_of_track[tracks_[r].id] = r;
  const auto count = [&](const Observed& point, Agreement& agreement) {
    bool projected = false;
    const bool seen = found(point, T_cw, current, projected);
    agreement.projected += projected;
    agreement.found += seen;
  };
  for (const Observed& point : past->features) {
    const auto it = region_of_track.find(point.track);
    if (it != region_of_track.end()) count(point, out[it->second]);
  }
  for (const Observed& point : past->background) count(point, out.back());
  return out;
}

// A region's found share is compared with the background's at the same baseline (what a still
// surface scores there: repeatability, viewpoint, pose error). Static evidence needs both
// baselines to agree (the long one shows slow drift that a few frames hide); either one well below
// is moving evidence.
InstanceMotionCheck::Evidence InstanceMotionCheck::evidence(const Agreement& recent, const Agreement& recent_background,
                                                            const Agreement& long_ago,
                                                            const Agreement& long_background) const {
  const auto relative = [&](const Agreement& region, const Agreement& background) -> std::optional<double> {
    if (region.projected < static_cast<std::size_t>(options_.min_points) ||
        background.projected < static_cast<std::size_t>(options_.min_points) || background.found == 0) {
      return std::nullopt;
    }
    return region.share() / background.share();
  };
  const std::optional<double> now = relative(recent, recent_background), before = relative(long_ago, long_background);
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
  } else if (evidence == Evidence::Moving || evidence == Evidence::Contradicted) {
    ++track.moving_streak;
    track.static_streak = 0;
    if (track.state != RegionState::Static || track.moving_streak >= options_.moving_frames ||
        evidence == Evidence::Contradicted) {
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
                                         const DepthMeasurements& depth, const FeatureSet& background,
                                         const DepthMeasurements& background_depth,
                                         const std::vector<int>& contradicted) {
  const Stopwatch time;
  CheckOutcome outcome;
  outcome.regions.resize(regions_.size());
  std::vector<int> region_of(features.size(), -1);
  for (std::size_t i = 0; i < features.size(); ++i) {
    region_of[i] = regions_.at(features.keypoints[i].pt);
    if (region_of[i] >= 0) ++outcome.regions[static_cast<std::size_t>(region_of[i])].features;
  }
  std::vector<Agreement> recent(regions_.size() + 1), long_ago(regions_.size() + 1);
  if (T_cw) {
    const Current current(cv::Size(camera_.width(), camera_.height()),
                          {{&features, &depth}, {&background, &background_depth}});
    const Past* near = reference(options_.baseline_frames);
    const Past* far = reference(options_.static_baseline_frames);
    recent = agreement(near, *T_cw, current);
    if (far != near) long_ago = agreement(far, *T_cw, current);
  }
  outcome.background_found = recent.back().share();
  outcome.background_found_long = long_ago.back().share();
  for (std::size_t r = 0; r < regions_.size(); ++r) {
    RegionJudgement& judgement = outcome.regions[r];
    Track& track = tracks_[r];
    judgement.track = track.id;
    judgement.label = track.label;
    judgement.area = regions_.area[r];
    judgement.used = track.state == RegionState::Static;
    judgement.projected = recent[r].projected;
    judgement.found = recent[r].found;
    judgement.projected_long = long_ago[r].projected;
    judgement.found_long = long_ago[r].found;
    const bool against_tracking = std::count(contradicted.begin(), contradicted.end(), static_cast<int>(r)) > 0;
    judge(against_tracking ? Evidence::Contradicted : evidence(recent[r], recent.back(), long_ago[r], long_ago.back()),
          track, judgement, outcome);
  }
  if (T_cw) remember(T_cw->inverse(), features, depth, region_of, background, background_depth);
  outcome.milliseconds = begin_ms_ + time.milliseconds();
  return outcome;
}

// The frame's masked features with depth (with their region's track) and every
// kBackgroundStride-th background feature with depth, fixed in the world.
void InstanceMotionCheck::remember(const SE3& T_wc, const FeatureSet& features, const DepthMeasurements& depth,
                                   const std::vector<int>& region_of, const FeatureSet& background,
                                   const DepthMeasurements& background_depth) {
  constexpr std::size_t kBackgroundStride = 4;  // a quarter of the background is yardstick enough
  Past past;
  past.frame = frame_;
  past.descriptors = features.descriptors.clone();
  past.background_descriptors = background.descriptors.clone();
  const auto world = [&](const FeatureSet& set, const DepthMeasurements& d, std::size_t i) {
    return T_wc * camera_.unproject_undistorted(set.undistorted[i], d.depth[i]);
  };
  for (std::size_t i = 0; i < features.size(); ++i) {
    if (region_of[i] < 0 || !depth.has(i)) continue;
    past.features.push_back({past.descriptors.ptr(static_cast<int>(i)), world(features, depth, i),
                             features.keypoints[i].octave, tracks_[static_cast<std::size_t>(region_of[i])].id});
  }
  for (std::size_t i = 0; i < background.size(); i += kBackgroundStride) {
    if (!background_depth.has(i)) continue;
    past.background.push_back({past.background_descriptors.ptr(static_cast<int>(i)),
                               world(background, background_depth, i), background.keypoints[i].octave, -1});
  }
  history_.push_back(std::move(past));
  const int kept = std::max(options_.baseline_frames, options_.static_baseline_frames) + 1;
  while (history_.size() > static_cast<std::size_t>(kept)) history_.pop_front();
}

}  // namespace sp
