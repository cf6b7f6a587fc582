#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace pcl
{

/** \brief An oriented box: centre, orthonormal axes (columns of \a axes) and half extents
 * along them, all in the frame the box was built in (metres). */
struct OrientedBox
{
  Eigen::Vector3f center = Eigen::Vector3f::Zero ();       ///< centre, metres
  Eigen::Matrix3f axes = Eigen::Matrix3f::Identity ();     ///< box axes as orthonormal columns
  Eigen::Vector3f half_extents = Eigen::Vector3f::Zero (); ///< half edge lengths along the axes, metres

  /** \brief True when \a p lies inside the box grown by \a margin (metres; negative: shrunk) on every face.
   */
  bool contains (const Eigen::Vector3f& p, float margin = 0.f) const
  {
    const Eigen::Vector3f local = axes.transpose () * (p - center);
    return (local.cwiseAbs ().array () <= (half_extents.array () + margin)).all ();
  }

  /** \brief The same box seen from another frame: \a transform maps this box's frame into it. */
  OrientedBox transformed (const Eigen::Isometry3f& transform) const
  {
    OrientedBox b;
    b.center = transform * center;
    b.axes = transform.linear () * axes;
    b.half_extents = half_extents;
    return b;
  }

  /** \brief The 8 corners. */
  std::vector<Eigen::Vector3f> corners () const;
};

/** \brief A closed interval of gripper openings [lo, hi] (radians). */
struct OpeningInterval
{
  float lo = 0.f; ///< smallest opening, radians
  float hi = 0.f; ///< largest opening, radians
};

/** \brief Idealized two-finger gripper used for the collision map and the reference check
 * (docs/architecture.md, "Gripper solids"; paper Sec. III-B, Fig. 4(a)).
 *
 * Gripper frame: origin at the centre of the palm's front face, where the fingers are
 * mounted; z is the approach axis (palm towards fingertips), y the closing axis, x = y × z.
 *
 * - Palm: an axis-aligned box {center, size} in the gripper frame (usually behind z = 0).
 * - Fingers: two boxes mirrored in y. The +y finger has its base at [0, b, 0] and at opening
 *   q points along u = (0, sin(q − q0), cos(q − q0)) with q0 = asin(b / L); it spans
 *   [0, L] along u, [−w/2, w/2] along x and [−t/2, t/2] along n = x × u (the thickness is
 *   centred on the line base + s·u). q = 0 brings both fingertips together on the z axis;
 *   q ∈ [0, q_open].
 *
 * Real grippers whose fingers differ (belts, phalanges, parallel jaws) are represented by an
 * idealized model that contains their real geometry; the presets document how.
 *
 * Beyond the collision solids the model carries what a robot integrator maps onto the arm
 * (docs/gripper.md): the kinematics (rotating fingers or parallel jaws, which says what
 * openingWidth() measures), the tool-centre point (getTcpPose()) and the named flange frame
 * (getFlangePose(), getFlangeName()), all in the gripper frame. They are not part of the
 * geometry: signature() and parameterHash() ignore them, so collision maps stay valid.
 *
 * A value type: copy it freely. Reading a gripper is an operation of the object (load(),
 * fromJson(), loadPresetOrFile()); on failure the object keeps its previous geometry and
 * getLastError() says why.
 */
class GripperModel
{
public:
  using Ptr = std::shared_ptr<GripperModel>;            ///< shared pointer
  using ConstPtr = std::shared_ptr<const GripperModel>; ///< shared pointer to const

  /** \brief How the real fingers move (what an opening means for the hand). */
  enum class Kinematics
  {
    ROTATING_FINGERS, ///< fingers turn about their bases; the opening q is their angle
    PARALLEL_JAW      ///< jaws translate along y; q stands for the jaw position (parallelJaw())
  };

  /** \brief The velvet_fingers preset. */
  GripperModel ();

  /** \brief A gripper from its parameters; check it with isValid().
   * \param[in] name a label for messages and files (not part of the geometry)
   * \param[in] palm_center centre of the palm box, gripper frame, metres
   * \param[in] palm_size edge lengths of the palm box along x, y, z, metres
   * \param[in] finger_base_offset b: the +y finger's base is at [0, b, 0], metres
   * \param[in] finger_length L, metres
   * \param[in] finger_width w along x, metres
   * \param[in] finger_thickness t across the finger in the y–z plane, metres
   * \param[in] opening_max q_open, the largest opening, radians */
  GripperModel (const std::string& name, const Eigen::Vector3f& palm_center, const Eigen::Vector3f& palm_size,
                float finger_base_offset, float finger_length, float finger_width, float finger_thickness,
                float opening_max);

  /** \brief Underactuated two-finger gripper with active belts (Velvet Fingers, Tincani et
   * al. 2012, used in the paper). Approximate dimensions read from the published figures,
   * not a datasheet: palm 90 × 90 × 80 mm behind the mounting face, fingers 110 mm long,
   * 40 mm wide, mounted 35 mm off the axis; each finger's two phalanges and belt, flexed or
   * straight, stay inside a 25 mm thick bar from base to tip, which the idealized finger
   * is; q_open = 1.0 rad (fingertips ~ 210 mm apart). Rotating fingers; TCP on the approach
   * axis half a finger length in front of the palm (z = 55 mm, the middle of the fingers
   * when they are parallel); flange "flange" at the palm's back face (z = −80 mm). */
  static GripperModel velvetFingers ();

  /** \brief Generic parallel-jaw gripper with 85 mm stroke (2F-85 class): palm 75 × 150 ×
   * 110 mm, jaw pads 40 mm long (from z = 0), 25 mm wide, 8 mm thick, each jaw translating
   * over y_j ∈ [0, 42.5 mm].
   *
   * How the parallel jaws fit the idealized model: with b = δ = 21.25 mm (half of one jaw's
   * travel) and L = √(δ² + 40²) mm, the rotating finger's tip at opening q sits at lateral
   * y = b + L sin(q − q0), which is taken as the jaw position y_j(q); q = 0 is closed
   * (y_j = 0) and q_open = 2·asin(δ/L) gives y_j = 42.5 mm. Every point of the real pad at
   * y_j lies within |y_j − b| + 4 mm ≤ 25.25 mm of the finger's centre line and within
   * [0, L] along it, so a finger thickness t = 50.5 mm contains the pad at every opening:
   * the check is conservative for the real jaws. Parallel-jaw kinematics (openingWidth() is
   * the distance between the pads' centre planes, 0 to 85 mm); TCP at the pads' centre
   * (z = 20 mm); flange "flange" at the palm's back face (z = −110 mm). */
  static GripperModel parallelJaw ();

  /** \brief Names of the presets ("velvet_fingers", "parallel_jaw"). */
  static std::vector<std::string> presetNames ();

  /** \brief Looks up the preset called \a name into \a gripper; false (nothing logged,
   * \a gripper unchanged) when there is none. */
  static bool fromPreset (const std::string& name, GripperModel& gripper);

  /** \brief Becomes the preset called \a name_or_path or else the gripper of that JSON file
   * (see load()). False, logged and in getLastError(), when it is neither a preset nor a
   * readable, valid gripper file; the gripper is unchanged then. */
  bool loadPresetOrFile (const std::string& name_or_path);

  /** \brief True when all sizes are positive, finite and at most 10 m, 0 ≤ b < L, q_open ∈ (0, π],
   * the TCP and flange poses are rigid with finite translations and the flange name is not empty.
   * A check: nothing is logged.
   * \param[out] error receives what is wrong when not null */
  bool isValid (std::string* error = nullptr) const;

  /** \brief Why the last load(), fromJson() or loadPresetOrFile() failed; empty after a
   * success. */
  const std::string& getLastError () const { return last_error_; }

  // ------------------------------------------------------------------ accessors
  /** \brief The name (a label; not part of the geometry or parameterHash()). */
  const std::string& getName () const { return name_; }
  /** \brief Sets the name. */
  void setName (const std::string& name) { name_ = name; }
  /** \brief Centre of the palm box, gripper frame, metres. */
  const Eigen::Vector3f& getPalmCenter () const { return palm_center_; }
  /** \brief Edge lengths of the palm box (x, y, z), metres. */
  const Eigen::Vector3f& getPalmSize () const { return palm_size_; }
  /** \brief Lateral offset b of the +y finger's base ([0, b, 0]), metres. */
  float getFingerBaseOffset () const { return finger_base_offset_; }
  /** \brief Finger length L along u, metres. */
  float getFingerLength () const { return finger_length_; }
  /** \brief Finger width w along x, metres. */
  float getFingerWidth () const { return finger_width_; }
  /** \brief Finger thickness t across u in the y–z plane, metres. */
  float getFingerThickness () const { return finger_thickness_; }
  /** \brief Half the finger's smallest dimension (width, thickness, length), metres: a finger
   * box shrunk by this much or more is empty, so contact insets must stay below it. */
  float maxContactInset () const
  {
    return 0.5f * std::min ({finger_width_, finger_thickness_, finger_length_});
  }
  /** \brief Largest opening q_open, radians. */
  float getOpeningMax () const { return opening_max_; }
  /** \brief q0 = asin(b / L), the opening at which the fingers are parallel to z, radians. */
  float getFingerParallelOpening () const;

  /** \brief Sets the palm box: \a center in the gripper frame and edge lengths \a size
   * along x, y, z, metres. */
  void setPalm (const Eigen::Vector3f& center, const Eigen::Vector3f& size)
  {
    palm_center_ = center;
    palm_size_ = size;
  }
  /** \brief Sets the fingers, metres: base offset b, length L, width w, thickness t (see the
   * class description). */
  void setFinger (float base_offset, float length, float width, float thickness)
  {
    finger_base_offset_ = base_offset;
    finger_length_ = length;
    finger_width_ = width;
    finger_thickness_ = thickness;
  }
  /** \brief Sets the largest opening q_open, radians. */
  void setOpeningMax (float q_open) { opening_max_ = q_open; }

  // ------------------------------------------------ hand description (not geometry)
  /** \brief Rotating fingers or parallel jaws (default ROTATING_FINGERS). */
  Kinematics getKinematics () const { return kinematics_; }
  /** \brief Sets the kinematics. */
  void setKinematics (Kinematics kinematics) { kinematics_ = kinematics; }
  /** \brief "rotating_fingers" or "parallel_jaw" (the JSON's "kinematics"). */
  static const char* kinematicsName (Kinematics kinematics);

  /** \brief The tool-centre point as a frame in the gripper frame (metres): where the hand
   * holds an object. Default: the gripper origin (identity), also for files without "tcp". */
  const Eigen::Isometry3f& getTcpPose () const { return tcp_; }
  /** \brief Sets the tool-centre point, gripper frame (must be rigid, see isValid()). */
  void setTcpPose (const Eigen::Isometry3f& tcp_in_gripper) { tcp_ = tcp_in_gripper; }

  /** \brief The flange frame (where the hand mounts on the arm) in the gripper frame. Unless
   * set (setFlange(), the JSON's "flange"), the centre of the palm box's back face (its −z
   * face), axes parallel to the gripper frame's. */
  Eigen::Isometry3f getFlangePose () const;
  /** \brief Name of the flange frame for planners and URDFs (default "flange"). */
  const std::string& getFlangeName () const { return flange_name_; }
  /** \brief Sets the flange frame's name and pose (gripper frame, rigid). */
  void setFlange (const std::string& name, const Eigen::Isometry3f& flange_in_gripper)
  {
    flange_name_ = name;
    flange_ = flange_in_gripper;
    has_flange_ = true;
  }

  /** \brief The hand's opening at opening angle \a q, metres: 2·(b + L·sin(q − q0)), the
   * lateral distance between the two fingertips' centre lines (0 at q = 0). For PARALLEL_JAW
   * grippers this is the jaw width (the distance between the pads' centre planes: parallelJaw()
   * maps the jaw position onto the fingertip); for rotating fingers the fingertip distance. */
  float openingWidth (float q) const;

  /** \brief Inverse of openingWidth() where it grows, on [0, min(q_open, q0 + π/2)]: the
   * opening angle (radians) at which the hand is \a width wide; false (q unchanged) when \a
   * width is outside that range's widths or not finite. */
  bool openingForWidth (float width, float& q) const;

  // ---------------------------------------------------------------------- IO
  /** \brief The gripper as the JSON object of docs/envelope_json.md and docs/gripper.md:
   * {"name", "palm": {"center", "size"}, "finger": {"base", "length", "width",
   * "thickness"}, "q_open", "kinematics", "tcp", "flange": {"name", "pose"}}; poses as
   * [x, y, z, qx, qy, qz, qw] in the gripper frame. The flange is written only when set.
   * \param[in] indent spaces per level; -1 for one line */
  std::string toJson (int indent = 2) const;

  /** \brief Becomes the gripper of \a text, an object as written by toJson() (a missing
   * "name" reads as "custom"; missing "kinematics", "tcp" and "flange" take their defaults,
   * so files written before they existed still load). False, logged and in getLastError(), on a syntax error,
   * a missing or non-numeric field, a finger base other than [0, b, 0] or invalid dimensions (isValid()); the
   * gripper is unchanged then. */
  bool fromJson (const std::string& text);

  /** \brief Writes toJson() to \a path.
   * \param[in] path the file to write
   * \param[out] error receives the reason when not null (a const operation keeps no last
   * error: docs/architecture.md, "Errors")
   * \return false, logged, when the file cannot be written */
  bool save (const std::string& path, std::string* error = nullptr) const;

  /** \brief Becomes the gripper of the JSON file \a path (see fromJson()); false, logged
   * and in getLastError(), when it is unreadable or invalid. */
  bool load (const std::string& path);

  /** \brief Canonical text of the geometric parameters (not the name), e.g. for messages. */
  std::string signature () const;

  /** \brief Stable 64-bit FNV-1a hash of signature(): equal for equal geometry, used by
   * collision-map files to detect a map built for another gripper. */
  std::uint64_t parameterHash () const;

  // ----------------------------------------------------------------- geometry
  /** \brief The palm box in the gripper frame. */
  OrientedBox palmBox () const;

  /** \brief The finger box at opening \a q (radians) in the gripper frame; \a side is +1 for
   * the +y finger and −1 for the mirrored one. */
  OrientedBox fingerBox (int side, float q) const;

  /** \brief True when \a p (gripper frame) lies inside the palm box grown by \a margin. */
  bool palmContains (const Eigen::Vector3f& p, float margin = 0.f) const
  {
    return palmBox ().contains (p, margin);
  }

  /** \brief The openings q ∈ [0, q_open] at which either finger box, grown by \a margin
   * on every face (shrunk when \a margin < 0), contains \a p (gripper frame). Exact for
   * margin ≤ 0 (solves the circle–rectangle intersection in the finger's rotation plane); a
   * shrink by half the smallest finger dimension or more covers nothing. Appends sorted, disjoint
   * intervals to \a intervals (cleared first) and returns how many. With margin = the
   * circumradius of a voxel cell centred at p this covers every q at which a finger box
   * intersects the cell (conservative). */
  std::size_t fingerCoverIntervals (const Eigen::Vector3f& p, float margin,
                                    std::vector<OpeningInterval>& intervals) const;

  /** \brief Hull [min lo, max hi] of fingerCoverIntervals(); false when p is never covered. */
  bool fingerCoverHull (const Eigen::Vector3f& p, float margin, OpeningInterval& hull) const;

  /** \brief An interval that contains fingerCoverHull (p, margin) for \a margin ≥ 0, in closed
   * form (no allocation, a few trigonometric calls): the collision pass's fast test. It may be
   * wider by 10⁻⁵ rad at either end; false when p is never covered.
   * \param[in] p the point, gripper frame, metres
   * \param[in] margin ≥ 0: growth of the finger boxes, metres
   * \param[out] hull the interval, radians */
  bool fingerCoverHullBound (const Eigen::Vector3f& p, float margin, OpeningInterval& hull) const;

  /** \brief Axis-aligned bounds (gripper frame) of the palm and the whole finger sweep over
   * [0, q_open], grown by \a margin. */
  Eigen::AlignedBox3f boundingBox (float margin = 0.f) const;

private:
  std::string name_;
  Eigen::Vector3f palm_center_;
  Eigen::Vector3f palm_size_;
  float finger_base_offset_;
  float finger_length_;
  float finger_width_;
  float finger_thickness_;
  float opening_max_;
  Kinematics kinematics_ = Kinematics::ROTATING_FINGERS;
  Eigen::Isometry3f tcp_ = Eigen::Isometry3f::Identity ();
  Eigen::Isometry3f flange_ = Eigen::Isometry3f::Identity ();
  std::string flange_name_ = "flange";
  bool has_flange_ = false;
  std::string last_error_;
};

} // namespace pcl
