#pragma once
// Options of the `place` config section: the vocabulary, the keyframe-database queries and
// relocalisation (tracking/relocaliser.h).
#include <string>

#include "core/options.h"
#include "place/keyframe_database.h"

namespace sp {

struct PlaceOptions {
  // DBoW2 text (ORB-SLAM's ORBvoc.txt) or Stillpoint binary, relative to the config file; empty:
  // no place recognition (a lost frame can then only re-match its reference keyframe).
  ConfigPath vocabulary;
  int direct_index_depth = 2;  // tree depth of the nodes BoW-guided matching compares under (ORB-SLAM: 2)
  // Relocalisation candidates (keyframe_database.h).
  double min_common_ratio = 0.8;
  double min_group_ratio = 0.75;
  int group_size = 10;
  int max_candidates = 20;  // tried per relocalisation at most, best group first
  // Verification of a candidate keyframe.
  int min_word_matches = 15;       // BoW-guided matches to try PnP
  int pnp_iterations = 300;        // RANSAC iterations (cv::solvePnPRansac)
  double pnp_error_px = 3.0;       // RANSAC inlier reprojection error [px]
  int min_pnp_inliers = 10;        // PnP inliers to go on to the pose optimisation
  double search_radius_px = 10.0;  // projection search for more matches [px per level scale]
  int min_inliers = 50;            // inliers after the optimisation to accept (ORB-SLAM: 50)
  int other_maps_every = 1;        // in a map started after a loss: try the other maps every N frames

  template <class V>
  void visit(V& v) {
    v("vocabulary", vocabulary, Spec("vocabulary file (ORBvoc.txt or .spvoc), relative to this file; empty: off"));
    v("direct_index_depth", direct_index_depth, Spec("tree depth of BoW-guided matching").range(0, 16));
    v("min_common_ratio", min_common_ratio, Spec("shared words a candidate needs, of the most").range(0.0, 1.0));
    v("min_group_ratio", min_group_ratio, Spec("group score a candidate needs, of the best").range(0.0, 1.0));
    v("group_size", group_size, Spec("covisible keyframes a score is accumulated over").range(0, 100));
    v("max_candidates", max_candidates, Spec("candidate keyframes tried per relocalisation").range(1, 1000));
    v("min_word_matches", min_word_matches, Spec("BoW-guided matches to try PnP").range(4, 10000));
    v("pnp_iterations", pnp_iterations, Spec("PnP RANSAC iterations").range(1, 100000));
    v("pnp_error_px", pnp_error_px, Spec("PnP RANSAC inlier error [px]").positive());
    v("min_pnp_inliers", min_pnp_inliers, Spec("PnP inliers to optimise the pose").range(4, 10000));
    v("search_radius_px", search_radius_px, Spec("projection search radius [px per level scale]").positive());
    v("min_inliers", min_inliers, Spec("inliers to accept a relocalisation").range(4, 10000));
    v("other_maps_every", other_maps_every, Spec("frames between tries in the other maps").range(1, 100000));
  }
  void check(Issues& issues, const std::string& prefix) const;

  PlaceQueryOptions query() const {
    PlaceQueryOptions out;
    out.min_common_ratio = min_common_ratio;
    out.min_group_ratio = min_group_ratio;
    out.group_size = static_cast<std::size_t>(group_size);
    return out;
  }
};

}  // namespace sp
