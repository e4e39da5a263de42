#include "io/dataset_options.h"

namespace sp {

const EnumNames<DatasetLayout>& enum_names(DatasetLayout) {
  static const EnumNames<DatasetLayout> names{{DatasetLayout::Auto, "auto"},
                                              {DatasetLayout::Tum, "tum"},
                                              {DatasetLayout::Euroc, "euroc"},
                                              {DatasetLayout::Kitti, "kitti"},
                                              {DatasetLayout::Stillpoint, "stillpoint"}};
  return names;
}

const EnumNames<BadFramePolicy>& enum_names(BadFramePolicy) {
  static const EnumNames<BadFramePolicy> names{{BadFramePolicy::Skip, "skip"}, {BadFramePolicy::Stop, "stop"}};
  return names;
}

}  // namespace sp
