#pragma once
// The outputs of a run, assembled from the atlas and the tracking stage's frame placements and
// written through io/: CameraTrajectory.txt and KeyFrameTrajectory.txt for the main map (the one
// with the most keyframes; other maps get a _mapN suffix), map.ply of the main map, run.json.
// Only once no other thread runs.
#include <filesystem>
#include <map>
#include <vector>

#include "io/run_record.h"
#include "map/map.h"
#include "system/tracking_stage.h"

namespace sp {

// Per map: keyframes culled by local mapping, with their pose relative to their parent.
using RetiredKeyframes = std::vector<std::map<Id, std::pair<Id, SE3>>>;

// Sets record.summary.main_map.
void write_run_outputs(const std::filesystem::path& out, const Atlas& atlas,
                       const std::vector<FramePlacement>& placements, const RetiredKeyframes& retired,
                       RunRecord& record);

}  // namespace sp
