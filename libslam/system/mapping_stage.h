#pragma once
// Stage 3 of the pipeline: local mapping of a keyframe (mapping/local_mapper.h), one LocalMapper
// per map of the atlas (a new map after a loss gets its own). Records what mapping did with each
// keyframe for run.json.
#include <atomic>
#include <memory>
#include <mutex>
#include <vector>

#include "io/run_record.h"
#include "mapping/local_mapper.h"
#include "system/run_geometry.h"
#include "system/tracking_stage.h"

namespace sp {

class MappingStage {
 public:
  MappingStage(const MappingOptions& options, const RunGeometry& geometry, std::vector<double> scales, Atlas& atlas);
  // newer_waiting: raised while a newer keyframe waits (local BA then ends early); may be null.
  // queue: keyframes waiting behind this one (recorded).
  void process(const KeyframeJob& job, const std::atomic<bool>* newer_waiting, std::size_t queue);

  // Only once mapping has stopped (outputs): the keyframe records, and per map the keyframes
  // culled so far (see LocalMapper::retired).
  const std::vector<KeyframeRecord>& records() const { return records_; }
  std::vector<std::map<Id, std::pair<Id, SE3>>> retired(std::size_t maps) const;

 private:
  LocalMapper& mapper(std::size_t map);

  MappingOptions options_;
  const RunGeometry& geometry_;
  std::vector<double> scales_;
  Atlas& atlas_;
  std::vector<std::unique_ptr<LocalMapper>> mappers_;  // one per map, made when its first keyframe comes
  std::vector<KeyframeRecord> records_;
};

}  // namespace sp
