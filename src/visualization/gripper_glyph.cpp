#include <pcl_grasp_envelope/visualization/gripper_glyph.h>

#include <algorithm>
#include <cmath>

pcl::GripperGlyph
pcl::makeGripperGlyph (const GripperModel& gripper, const Eigen::Isometry3f& gripper_in_map, float q)
{
  GripperGlyph glyph;
  glyph.opening = std::min (std::max (q, 0.f), gripper.getOpeningMax ());
  glyph.palm = gripper.palmBox ().transformed (gripper_in_map);
  glyph.finger_plus = gripper.fingerBox (+1, glyph.opening).transformed (gripper_in_map);
  glyph.finger_minus = gripper.fingerBox (-1, glyph.opening).transformed (gripper_in_map);
  return glyph;
}

float
pcl::glyphOpening (const GripperModel& gripper, float q_min, float q_max)
{
  const float q_open = gripper.getOpeningMax ();
  if (!std::isfinite (q_min) || !std::isfinite (q_max) || q_max < q_min)
    return 0.5f * q_open;
  return std::min (std::max (0.5f * (q_min + q_max), 0.f), q_open);
}

std::vector<pcl::FootprintCell>
pcl::voxelizeGripperFootprint (const GripperModel& gripper, const Eigen::Isometry3f& gripper_in_primitive,
                               const Eigen::Isometry3f& primitive_in_map, float resolution, float margin)
{
  std::vector<FootprintCell> cells;
  if (!(resolution > 0.f) || !std::isfinite (resolution) || !std::isfinite (margin))
    return cells;
  margin = std::max (margin, 0.f);

  // Bounds of palm + whole finger sweep, moved into the primitive frame: the cells to test.
  const Eigen::AlignedBox3f local = gripper.boundingBox (margin);
  Eigen::AlignedBox3f reach;
  for (int c = 0; c < 8; ++c)
    reach.extend (gripper_in_primitive * local.corner (static_cast<Eigen::AlignedBox3f::CornerType> (c)));
  const Eigen::Vector3i lo = (reach.min () / resolution).array ().floor ().cast<int> ();
  const Eigen::Vector3i hi = (reach.max () / resolution).array ().floor ().cast<int> ();
  // A gripper is ~0.3 m across; a grid this coarse can only come from nonsense input.
  const Eigen::Vector3i extent = hi - lo + Eigen::Vector3i::Ones ();
  if ((extent.array () <= 0).any () || static_cast<double> (extent.x ()) * extent.y () * extent.z () > 5e7)
    return cells;

  const Eigen::Isometry3f primitive_to_gripper = gripper_in_primitive.inverse ();
  const OrientedBox palm = gripper.palmBox ();
  OpeningInterval hull;
  for (int i = lo.x (); i <= hi.x (); ++i)
    for (int j = lo.y (); j <= hi.y (); ++j)
      for (int k = lo.z (); k <= hi.z (); ++k)
      {
        const Eigen::Vector3f center_primitive
          = (Eigen::Vector3f (i, j, k) + Eigen::Vector3f::Constant (0.5f)) * resolution;
        const Eigen::Vector3f p = primitive_to_gripper * center_primitive;
        FootprintCell cell;
        if (palm.contains (p, margin))
          cell.part = FootprintCell::Part::PALM;
        else if (gripper.fingerCoverHull (p, margin, hull))
        {
          cell.part = FootprintCell::Part::FINGER;
          cell.openings = hull;
        }
        else
          continue;
        cell.cell = Eigen::Vector3i (i, j, k);
        cell.center = primitive_in_map * center_primitive;
        cells.push_back (cell);
      }
  return cells;
}
