#pragma once

#include <pcl_grasp_envelope/common/camera_intrinsics.h>
#include <pcl_grasp_envelope/io/frame_sequence.h>

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

namespace pcl
{

/** \brief Where the frames of a pipeline run come from: the simulator, a recorded sequence or
 * a live sensor, read one frame at a time.
 *
 * Usage: open(), then next() until it returns false; getLastError() is empty at a normal end
 * of the stream and names the problem otherwise. Frames are pcl::SensorFrame: an organized cloud in
 * the camera optical frame (label = instance id when the source has labels), the camera-to-map
 * pose (identity when the source has none) and the intrinsics.
 */
class FrameSource
{
public:
  using Ptr = std::shared_ptr<FrameSource>;            ///< shared pointer to a source
  using ConstPtr = std::shared_ptr<const FrameSource>; ///< shared pointer to a const source

  virtual ~FrameSource () = default;

  /** \brief Opens the source; false with getLastError() naming the problem (missing
   * directory, no frames, bad poses, no device, ...). */
  virtual bool open () = 0;

  /** \brief The next frame; false at the end of the stream (getLastError() empty) or on an
   * error (getLastError() set). */
  virtual bool next (SensorFrame& frame) = 0;

  /** \brief Number of frames the source will deliver after open(), 0 when unknown. */
  virtual std::size_t size () const = 0;

  /** \brief True when frame labels are instance ids (0 = background) to fuse per object. */
  virtual bool hasInstanceLabels () const { return false; }

  /** \brief True when frames carry camera poses (otherwise the camera is taken as static and
   * the map frame is the camera frame of the first frame). */
  virtual bool hasPoses () const = 0;

  /** \brief Short description for messages, e.g. "simulator (shelf, seed 1)". */
  virtual std::string describe () const = 0;

  /** \brief True when camera \a camera (SensorFrame::camera) has a background frame: its view
   * of the empty scene, to subtract from its frames. None by default. */
  virtual bool hasBackground (int camera) const
  {
    (void)camera;
    return false;
  }

  /** \brief Reads the background frame of camera \a camera (see hasBackground()): an organized
   * cloud in that camera's optical frame with its intrinsics and pose, like a frame.
   * \param[in] camera the camera number (SensorFrame::camera of its frames)
   * \param[out] frame the background; unchanged on failure
   * \return false with getLastError() when the camera has no background or it cannot be read
   * (the default: sources without backgrounds). */
  virtual bool readBackground (int camera, SensorFrame& frame);

  /** \brief Why the last open() or next() failed; empty after a success and at a normal end
   * of the stream. */
  const std::string& getLastError () const { return last_error_; }

protected:
  /** \brief Reports a failure this source found: logs \a message with reportError() under
   * \a where and keeps it for getLastError().
   * \param[in] where the reporting method, "pcl::Class::method"
   * \param[in] message what is wrong, in words a user can act on
   * \return false */
  bool fail (const char* where, const std::string& message);

  /** \brief Keeps for getLastError() a failure that the callee which found it has logged
   * already (a FrameSequence, the simulator), so it is logged once.
   * \param[in] message the callee's message
   * \return false */
  bool keepError (const std::string& message);

  /** \brief The message getLastError() returns. */
  std::string last_error_;
};

/** \brief A recorded sequence read with FrameSequence: a directory of organized PCD files
 * (x y z, optional rgb/rgba and label = instance id; intrinsics estimated per cloud unless
 * given) or of 16-bit depth PNGs (intrinsics and depth scale), with TUM poses (one line per
 * frame file; fewer lines than frames is an error) or per-frame pose matrices — read as
 * pcl_ge_fuse reads them. FrameSequence loads the files directly rather than through
 * pcl::PCDGrabber, so errors name the file and no thread runs in the background.
 *
 * Without poses every frame gets the identity: a static camera whose frame is the map frame. */
class SequenceFrameSource : public FrameSource
{
public:
  /** \brief PCD directory (\a tum_poses empty: per-frame pose files if present, else none). */
  static Ptr pcdDirectory (const std::string& directory, const std::string& tum_poses = "",
                           std::size_t max_frames = 0, std::size_t stride = 1);

  /** \brief Depth-PNG directory with \a intrinsics and \a depth_scale (raw units per metre);
   * \a intrinsics apply to frames without an intrinsics file (FrameSequence says which files). */
  static Ptr depthDirectory (const std::string& directory, const CameraIntrinsics& intrinsics,
                             float depth_scale, const std::string& tum_poses = "", std::size_t max_frames = 0,
                             std::size_t stride = 1);

  /** \brief Depth-PNG directory whose frames all have intrinsics files (`X.intrinsics.txt` or
   * `camera-N.intrinsics.txt`, see FrameSequence), e.g. a camera rig's, with \a depth_scale
   * (raw units per metre). */
  static Ptr depthDirectory (const std::string& directory, float depth_scale,
                             const std::string& tum_poses = "", std::size_t max_frames = 0,
                             std::size_t stride = 1);

  bool open () override;
  bool next (SensorFrame& frame) override;
  std::size_t size () const override { return sequence_.size (); }
  bool hasInstanceLabels () const override { return has_labels_; }
  bool hasPoses () const override { return sequence_.hasPoses (); }
  std::string describe () const override;
  bool hasBackground (int camera) const override { return sequence_.hasBackground (camera); }
  bool readBackground (int camera, SensorFrame& frame) override;

  /** \brief The sequence read (after open()): frame files, intrinsics sources, backgrounds. */
  const FrameSequence& getSequence () const { return sequence_; }

private:
  SequenceFrameSource () = default;

  bool depth_ = false;
  bool has_intrinsics_ = false;
  std::string directory_;
  std::string tum_poses_;
  CameraIntrinsics intrinsics_;
  float depth_scale_ = 1000.f;
  FrameSequence sequence_;
  bool has_labels_ = false;
  std::size_t position_ = 0;
};

/** \brief Parses intrinsics "fx fy cx cy width height" (spaces or commas) or the preset name
 * "primesense" (also "xtion", "kinect": CameraIntrinsics::primeSenseDefault()).
 *
 * \param[in] text the intrinsics as written on a command line
 * \param[out] intrinsics the parsed intrinsics; unchanged on failure
 * \param[out] error receives the reason when not null: not six fields, a field that is not a
 * number, a width or height that is not whole, or intrinsics that are not valid
 * \return false on failure, logged with reportError()
 */
bool parseIntrinsics (const std::string& text, CameraIntrinsics& intrinsics, std::string* error = nullptr);

} // namespace pcl
