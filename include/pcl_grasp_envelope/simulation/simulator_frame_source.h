#pragma once

#include <pcl_grasp_envelope/io/frame_source.h>
#include <pcl_grasp_envelope/simulation/scene_simulator.h>

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

namespace pcl
{

/** \brief Frames rendered by the SceneSimulator (the default source of the pipeline): the
 * scene is generated in open(); its ground truth stays available through getScene(). */
class SimulatorFrameSource : public FrameSource
{
public:
  using Ptr = std::shared_ptr<SimulatorFrameSource>; ///< shared pointer to a source

  /** \brief A source rendering the scene of \a simulator (a copy of it; change it later
   * through getSimulator()). */
  explicit SimulatorFrameSource (const SceneSimulator& simulator = SceneSimulator ()) : simulator_ (simulator)
  {
  }

  /** \brief The simulator whose settings open() uses. */
  SceneSimulator& getSimulator () { return simulator_; }

  bool open () override;
  bool next (SensorFrame& frame) override;
  std::size_t size () const override { return frames_.size (); }
  bool hasInstanceLabels () const override { return true; }
  bool hasPoses () const override { return true; }
  std::string describe () const override;

  /** \brief The generated scene with its ground truth (null before open()). */
  SimulatedScene::ConstPtr getScene () const { return scene_; }

private:
  SceneSimulator simulator_;
  SimulatedScene::Ptr scene_;
  std::vector<SensorFrame> frames_;
  std::size_t position_ = 0;
};

} // namespace pcl
