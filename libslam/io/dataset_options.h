#pragma once
// Options of the `dataset` config section: how a dataset folder is read.
#include <string>

#include "core/options.h"

namespace sp {

enum class DatasetLayout { Auto, Tum, Euroc, Kitti, Stillpoint };
const EnumNames<DatasetLayout>& enum_names(DatasetLayout);

// What happens to a frame whose files are missing, unreadable or inconsistent.
enum class BadFramePolicy {
  Skip,  // warn, count it in the run record, continue with the next frame
  Stop,  // fail with a message naming the file and the list line
};
const EnumNames<BadFramePolicy>& enum_names(BadFramePolicy);

struct DatasetOptions {
  DatasetLayout layout = DatasetLayout::Auto;  // folder layout; auto detects it from the files
  double association_max_dt = 0.02;            // [s] TUM: max |t_rgb - t_depth| for a pair
  BadFramePolicy on_bad_frame = BadFramePolicy::Stop;

  template <class V>
  void visit(V& v) {
    v("layout", layout, Spec("dataset layout: auto, tum, euroc, kitti or stillpoint"));
    v("association_max_dt", association_max_dt,
      Spec("TUM: largest |t_rgb - t_depth| [s] for an rgb/depth pair").positive().max(1.0));
    v("on_bad_frame", on_bad_frame, Spec("bad frames: skip (warn and count) or stop (fail)"));
  }
  void check(Issues&, const std::string&) const {}
};

}  // namespace sp
