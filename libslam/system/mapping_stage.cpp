#include "system/mapping_stage.h"

#include "core/stopwatch.h"

namespace sp {

MappingStage::MappingStage(const MappingOptions& options, const RunGeometry& geometry, std::vector<double> scales,
                           Atlas& atlas)
    : options_(options), geometry_(geometry), scales_(std::move(scales)), atlas_(atlas) {}

LocalMapper& MappingStage::mapper(std::size_t map) {
  while (mappers_.size() <= map) {
    mappers_.push_back(std::make_unique<LocalMapper>(options_, geometry_.model, geometry_.camera, scales_));
  }
  return *mappers_[map];
}

void MappingStage::process(const KeyframeJob& job, const std::atomic<bool>* newer_waiting, std::size_t queue) {
  if (atlas_.merged_into(job.map)) return;  // merged away while queued: the keyframe moved, mapped as it was
  const Stopwatch time;
  const MappingStats stats = mapper(job.map).process(job.keyframe, atlas_.map(job.map), newer_waiting);
  KeyframeRecord record;
  record.frame = job.frame;
  record.map = job.map;
  record.keyframe = job.keyframe;
  record.queue = queue;
  record.culled_points = stats.culled_points;
  record.new_points = stats.new_points;
  record.fused = stats.fused;
  record.ba_outliers = stats.ba_outliers;
  record.culled_keyframes = stats.culled_keyframes;
  record.ba_ms = stats.ba_ms;
  record.cull_points_ms = stats.cull_points_ms;
  record.triangulate_ms = stats.triangulate_ms;
  record.fuse_ms = stats.fuse_ms;
  record.connections_ms = stats.connections_ms;
  record.cull_keyframes_ms = stats.cull_keyframes_ms;
  record.ba_keyframes = stats.ba.keyframes;
  record.ba_fixed = stats.ba.fixed;
  record.ba_points = stats.ba.points;
  record.ba_observations = stats.ba.observations;
  record.ba_iterations = stats.ba.iterations;
  record.shared_lock = stats.shared;
  record.exclusive_lock = stats.exclusive;
  record.cpu_ms = stats.cpu_ms;
  record.total_ms = time.milliseconds();
  records_.push_back(record);
}

std::vector<std::map<Id, std::pair<Id, SE3>>> MappingStage::retired(std::size_t maps) const {
  std::vector<std::map<Id, std::pair<Id, SE3>>> out;
  for (const auto& m : mappers_) out.push_back(m->retired());
  while (out.size() < maps) out.emplace_back();
  return out;
}

}  // namespace sp
