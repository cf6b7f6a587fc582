#include <pcl_grasp_envelope/simulation/simulator_frame_source.h>

#include <sstream>

bool
pcl::SimulatorFrameSource::open ()
{
  last_error_.clear ();
  scene_.reset (new SimulatedScene);
  if (!simulator_.compute (*scene_))
  {
    scene_.reset ();
    return keepError ("simulator: " + simulator_.getLastError ());
  }
  frames_ = toFrames (*scene_);
  position_ = 0;
  if (frames_.empty ())
    return fail ("pcl::SimulatorFrameSource::open", "simulator: the scene has no frames");
  return true;
}

bool
pcl::SimulatorFrameSource::next (SensorFrame& frame)
{
  last_error_.clear ();
  if (position_ >= frames_.size ())
    return false;
  frame = frames_[position_++];
  return true;
}

std::string
pcl::SimulatorFrameSource::describe () const
{
  std::ostringstream s;
  s << "simulator (" << (simulator_.getSceneKind () == SimulatedSceneKind::SHELF ? "shelf" : "table")
    << ", seed " << simulator_.getSeed () << ", " << simulator_.getNumObjects () << " objects, target "
    << simulatedObjectKindName (simulator_.getTargetKind ()) << ")";
  return s.str ();
}
