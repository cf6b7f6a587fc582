#include <pcl_grasp_envelope/occupancy_source.h>

const char*
pcl::toString (CellLabel label)
{
  switch (label)
  {
    case CellLabel::Free: return "free";
    case CellLabel::Unknown: return "unknown";
    case CellLabel::Background: return "background";
    case CellLabel::OtherObject: return "other";
    case CellLabel::Target: return "target";
  }
  return "invalid";
}
