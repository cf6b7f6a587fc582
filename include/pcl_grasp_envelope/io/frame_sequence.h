#pragma once

#include <pcl_grasp_envelope/common/camera_intrinsics.h>
#include <pcl_grasp_envelope/io/pose_io.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Geometry>

#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace pcl
{

/** \brief One frame of a recorded RGB-D sequence. */
struct SensorFrame
{
  using Cloud = pcl::PointCloud<pcl::PointXYZRGBL>; ///< the cloud type of every frame

  /** \brief Organized cloud in the camera optical frame (z forward), metres; NaN where there is
   * no measurement; label 0 when the source has no labels. */
  Cloud::Ptr cloud;
  /** \brief True when the sequence has a pose for this frame. */
  bool has_pose = false;
  /** \brief Camera-to-map pose (identity when has_pose is false). */
  Eigen::Isometry3f camera_to_map = Eigen::Isometry3f::Identity ();
  /** \brief Intrinsics of the cloud: read from a file, given, or estimated from the organized cloud. */
  CameraIntrinsics intrinsics;
  /** \brief True when the intrinsics were estimated from the cloud (PCD sources without given intrinsics). */
  bool intrinsics_estimated = false;
  /** \brief The intrinsics file the intrinsics were read from (`X.intrinsics.txt` or
   * `camera-N.intrinsics.txt`); empty when they were given to the sequence or estimated. */
  std::string intrinsics_path;
  /** \brief Camera number N of a camera-rig frame `NAME-N.depth.png` (see FrameSequence); -1
   * for frames of sequences that are not a rig. */
  int camera = -1;
  /** \brief Seconds: from the TUM file, else from a PCL grabber file name
   * (`frame_YYYYMMDDTHHMMSS.ffffff.pcd`, seconds since 1970), else the frame's file index. */
  double timestamp = 0.0;
  /** \brief The file the frame was read from. */
  std::string source_path;
  /** \brief Position in the sequence after stride (0, 1, 2, ...). */
  std::size_t index = 0;
  /** \brief Position of the file among all frame files of the directory, sorted by name. */
  std::size_t file_index = 0;
};

/** \brief Where the poses of a sequence come from. */
enum class PoseSource
{
  NONE,            ///< no poses ("no pose" on every frame)
  TUM_FILE,        ///< one line per frame file of a TUM trajectory, in name order
  PER_FRAME_MATRIX ///< `X.pose.txt` (4 × 4 camera-to-map) beside each frame `X.depth.png` / `X.png` / `X.pcd`
};

/** \brief A recorded frame sequence: a directory of organized PCD files or of 16-bit depth PNGs,
 * with optional camera poses, read frame by frame.
 *
 * Frames are the directory's `*.pcd` files (other files, e.g. TIFFs, are ignored), or its
 * `*.depth.png` files (the 7-Scenes layout) or, when there are none, all its `*.png` files,
 * sorted by name. Poses come from a TUM file given to open*(), with one line per frame file
 * (fewer lines than frames is an error; extra lines are ignored with a warning), or else from
 * per-frame 4 × 4 matrix files beside the frames when every frame has one.
 *
 * **Depth directories: intrinsics per frame.** Each depth frame `X.depth.png` (or `X.png`) takes
 * its intrinsics, in this order of precedence, from
 * 1. `X.intrinsics.txt` beside it (readIntrinsicsMatrixFile(): the 3 × 3 K, optionally the size),
 * 2. `camera-N.intrinsics.txt` of its camera N (see below),
 * 3. the intrinsics given to openDepthDirectory() (a program's single intrinsics option), which
 *    thus apply only to frames without a file of their own,
 * and a frame with none of them is an error at open(). A file without a size line takes each
 * image's size, so frames of different sizes work; the file is checked against the image
 * (fitIntrinsicsToImage()) when the frame is read.
 *
 * **Camera rigs.** A frame `NAME-N.depth.png` (N: the digits after the last '-') belongs to
 * camera N when the directory holds `camera-N.intrinsics.txt` or `camera-N.pose.txt` (a 4 × 4
 * camera-to-map matrix, used when the frame has no `X.pose.txt`). A directory with such camera
 * files is a rig: its depth images that belong to no camera and have no `X.intrinsics.txt`
 * (e.g. a height map) are not frames (a warning lists them). `background-N.depth.png` is camera N's view of
 * the empty scene: never a frame, it is read with readBackground() (intrinsics and pose from
 * `background-N.*`, else from camera N's files, else the given intrinsics). This is the layout of a fixed
 * multi-camera picking cell (`input-N.depth.png`, `background-N.depth.png`, `camera-N.intrinsics.txt`,
 * `camera-N.pose.txt`); its depth units are given as the depth scale (10000 for 0.1 mm).
 *
 * Files are loaded directly (not through pcl::PCDGrabber) so frames can be read in any order,
 * errors name the file, and nothing runs in a background thread.
 *
 * \code
 * pcl::FrameSequence seq;
 * seq.setStride (2);
 * if (!seq.openDepthDirectory ("frames", {585, 585, 320, 240, 640, 480}, 1000.f))
 *   std::cerr << seq.getLastError () << "\n";
 * pcl::SensorFrame f;
 * for (std::size_t i = 0; i < seq.size (); ++i)
 *   if (seq.readFrame (i, f)) integrate (*f.cloud, f.camera_to_map, f.intrinsics);
 * \endcode
 */
class FrameSequence
{
public:
  using Ptr = std::shared_ptr<FrameSequence>;            ///< shared pointer to a sequence
  using ConstPtr = std::shared_ptr<const FrameSequence>; ///< shared pointer to a const sequence

  /** \brief A sequence with nothing open. */
  FrameSequence () = default;

  /** \brief Uses every k-th frame file (k ≥ 1; default 1). Pose lines still count per file. */
  void setStride (std::size_t k) { stride_ = k == 0 ? 1 : k; }
  /** \brief The stride (see setStride()). */
  std::size_t getStride () const { return stride_; }

  /** \brief At most \a n frames after the stride (0: all, the default). */
  void setMaxFrames (std::size_t n) { max_frames_ = n; }
  /** \brief The frame limit (see setMaxFrames()). */
  std::size_t getMaxFrames () const { return max_frames_; }

  /** \brief Depth-image pixels farther than \a metres become NaN (default: no limit; raw 0 and
   * 65535 are always invalid). Not applied to PCD frames. */
  void setMaxDepth (float metres) { max_depth_ = metres; }

  /** \brief Intrinsics for PCD frames instead of estimating them from each cloud; must match
   * the cloud size. */
  void setIntrinsics (const CameraIntrinsics& intrinsics)
  {
    pcd_intrinsics_ = intrinsics;
    has_pcd_intrinsics_ = true;
  }

  /** \brief Opens a directory of organized PCD files (x y z, optional rgb/rgba and label),
   * with optional TUM poses (\a tum_poses empty: per-frame pose files if present, else none).
   * \param[in] directory the directory of the frames
   * \param[in] tum_poses a TUM trajectory file with one line per frame file, or empty
   * \return false, logged and in getLastError(), on a missing or unreadable directory, no
   * frames, or bad poses. */
  bool openPCDDirectory (const std::string& directory, const std::string& tum_poses = "");

  /** \brief Opens a directory of 16-bit depth PNGs with the given intrinsics and depth scale
   * (raw units per metre: 1000 for millimetres, 5000 for TUM, 10000 for 0.1 mm), poses as for
   * openPCDDirectory(). \a intrinsics apply to the frames without an intrinsics file of their own
   * or of their camera (see the class). The first frame is read to check it decodes and matches
   * its intrinsics.
   * \param[in] directory the directory of the frames
   * \param[in] intrinsics the depth camera's intrinsics, of the images' size
   * \param[in] depth_scale raw depth units per metre (> 0)
   * \param[in] tum_poses a TUM trajectory file with one line per frame file, or empty
   * \return false, logged and in getLastError(), on the failures of openPCDDirectory(),
   * invalid intrinsics, a depth scale that is not positive, a corrupt intrinsics file, or a first
   * frame that does not decode or does not match its intrinsics. */
  bool openDepthDirectory (const std::string& directory, const CameraIntrinsics& intrinsics,
                           float depth_scale, const std::string& tum_poses = "");

  /** \brief Opens a directory of 16-bit depth PNGs whose frames all have intrinsics files
   * (`X.intrinsics.txt` or `camera-N.intrinsics.txt`, see the class).
   * \param[in] directory the directory of the frames
   * \param[in] depth_scale raw depth units per metre (> 0)
   * \param[in] tum_poses a TUM trajectory file with one line per frame file, or empty
   * \return false, logged and in getLastError(), on the failures of the other overload or a
   * frame without an intrinsics file. */
  bool openDepthDirectory (const std::string& directory, float depth_scale,
                           const std::string& tum_poses = "");

  /** \brief Only frame files whose names start with \a prefix (e.g. "input-"; default empty:
   * all). Takes effect at the next open. */
  void setFramePrefix (const std::string& prefix) { frame_prefix_ = prefix; }

  /** \brief Number of frames whose intrinsics come from a file (after stride and max frames). */
  std::size_t numFramesWithIntrinsicsFiles () const;

  /** \brief Camera numbers that have a background image `background-N.depth.png`, ascending. */
  std::vector<int> getBackgroundCameras () const;

  /** \brief True when camera \a camera has a background image (see the class). */
  bool hasBackground (int camera) const;

  /** \brief Reads camera \a camera's background image (the empty scene) like a frame: depth
   * scale and maximum depth of the sequence, intrinsics and pose as the class says (has_pose
   * false when none is found), `camera` set, `index` and `file_index` 0.
   * \param[in] camera the camera number N of `background-N.depth.png`
   * \param[out] frame the background; unchanged on failure
   * \return false, logged and in getLastError(), when no depth directory is open, the camera
   * has no background, or its files are unreadable or do not fit. */
  bool readBackground (int camera, SensorFrame& frame);

  /** \brief Number of frames after stride and max frames. */
  std::size_t size () const;

  /** \brief Number of frame files in the directory (before stride). */
  std::size_t numFiles () const { return files_.size (); }

  /** \brief Where the poses come from. */
  PoseSource getPoseSource () const { return pose_source_; }

  /** \brief True when frames have poses. */
  bool hasPoses () const { return pose_source_ != PoseSource::NONE; }

  /** \brief Path of frame \a i (after stride). */
  std::string framePath (std::size_t i) const { return files_.at (fileIndex (i)); }

  /** \brief Reads frame \a i (0 ≤ i < size()).
   * \param[in] i position of the frame after stride
   * \param[out] frame the frame; unchanged on failure
   * \return false, logged and in getLastError(), on
   * a corrupt or unreadable file, an unorganized PCD, or a size mismatch with the intrinsics. */
  bool readFrame (std::size_t i, SensorFrame& frame);

  /** \brief The reason of the last failure; empty after a success. */
  const std::string& getLastError () const { return last_error_; }

private:
  enum class Kind
  {
    NONE,
    PCD,
    DEPTH_PNG
  };

  // Where a depth image's intrinsics come from.
  struct IntrinsicsEntry
  {
    CameraIntrinsics intrinsics; // from a file: size 0 x 0 when the file gives none
    std::string path;            // the file, empty for the given intrinsics
  };

  bool openCommon (const char* where, const std::string& directory, Kind kind, const std::string& tum_poses);
  bool openDepth (const char* where, const std::string& directory, const CameraIntrinsics* intrinsics,
                  float depth_scale, const std::string& tum_poses);
  bool selectDepthFrames (const char* where, const std::string& directory);
  bool resolveIntrinsics (const char* where, const std::string& frame_path, int camera,
                          IntrinsicsEntry& entry);
  bool readDepthFrame (const char* where, const std::string& path, const IntrinsicsEntry& entry,
                       SensorFrame& result);
  bool fail (const char* where, const std::string& message);
  bool keepError (const std::string& message);
  std::size_t fileIndex (std::size_t i) const { return i * stride_; }

  Kind kind_ = Kind::NONE;
  std::size_t stride_ = 1;
  std::size_t max_frames_ = 0;
  float max_depth_ = std::numeric_limits<float>::infinity ();
  CameraIntrinsics pcd_intrinsics_;
  bool has_pcd_intrinsics_ = false;
  CameraIntrinsics depth_intrinsics_;
  bool has_depth_intrinsics_ = false;
  float depth_scale_ = 1000.f;
  std::string frame_prefix_;
  std::string directory_;
  std::vector<std::string> files_;
  std::vector<int> cameras_;                             // by file index: camera number or -1
  std::vector<IntrinsicsEntry> intrinsics_;              // by file index (depth directories)
  std::vector<std::pair<int, std::string>> backgrounds_; // camera number, background image
  std::vector<StampedPose> poses_;                       // by file index, when pose_source_ != NONE
  PoseSource pose_source_ = PoseSource::NONE;
  std::string last_error_;
};

/** \brief All files in \a directory (not recursive) whose names end with \a suffix, sorted by name.
 *
 * \param[in] directory the directory to list
 * \param[in] suffix the end of the names to keep, e.g. ".depth.png"
 * \param[out] files full paths of the matching files (cleared first)
 * \param[out] error receives the reason when not null: the directory is missing, not a
 * directory, or unreadable
 * \return false on failure, logged with reportError()
 */
bool listFilesWithSuffix (const std::string& directory, const std::string& suffix,
                          std::vector<std::string>& files, std::string* error = nullptr);

} // namespace pcl
