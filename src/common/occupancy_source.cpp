#include <pcl_grasp_envelope/common/occupancy_source.h>

const char*
pcl::cellLabelName (CellLabel label)
{
  switch (label)
  {
  case CellLabel::FREE:
    return "free";
  case CellLabel::UNKNOWN:
    return "unknown";
  case CellLabel::BACKGROUND:
    return "background";
  case CellLabel::OTHER_OBJECT:
    return "other";
  case CellLabel::TARGET:
    return "target";
  }
  return "invalid";
}
