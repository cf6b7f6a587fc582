#pragma once

#include <embree3/rtcore.h>

#include <memory>
#include <string>

namespace pcl
{
namespace grasp_envelope
{
namespace embree
{

/** \brief Releases an Embree device (for std smart pointers). */
struct DeviceDeleter
{
  /** \brief Releases \a d (null: nothing). */
  void operator() (RTCDevice d) const
  {
    if (d)
      rtcReleaseDevice (d);
  }
};
/** \brief Releases an Embree scene (for std smart pointers). */
struct SceneDeleter
{
  /** \brief Releases \a s (null: nothing). */
  void operator() (RTCScene s) const
  {
    if (s)
      rtcReleaseScene (s);
  }
};
/** \brief Releases an Embree geometry (for std smart pointers). */
struct GeometryDeleter
{
  /** \brief Releases \a g (null: nothing). */
  void operator() (RTCGeometry g) const
  {
    if (g)
      rtcReleaseGeometry (g);
  }
};

/** \brief Shared owner of an Embree device (scenes keep their device alive). */
using DevicePtr = std::shared_ptr<RTCDeviceTy>;
/** \brief Owner of an Embree scene. */
using ScenePtr = std::unique_ptr<RTCSceneTy, SceneDeleter>;
/** \brief Owner of an Embree geometry. */
using GeometryPtr = std::unique_ptr<RTCGeometryTy, GeometryDeleter>;

/** \brief Creates a device (config string as for rtcNewDevice); throws pcl::PCLException
 * naming Embree's error when it fails. */
DevicePtr createDevice (const char* config = nullptr);

/** \brief The process-wide default device, created on first use (thread-safe). */
DevicePtr defaultDevice ();

/** \brief Embree's last error on \a device as text ("no error" when none). */
std::string lastError (RTCDevice device);

/** \brief Sets flush-to-zero and denormals-are-zero for this thread while alive (Embree's
 * advice for tracing threads) and restores the previous mode after. */
class ScopedDenormalsOff
{
public:
  ScopedDenormalsOff ();
  ~ScopedDenormalsOff ();
  ScopedDenormalsOff (const ScopedDenormalsOff&) = delete;
  ScopedDenormalsOff& operator= (const ScopedDenormalsOff&) = delete;

private:
  unsigned int saved_csr_;
};

/** \brief Fills a single ray-hit query: origin, unit direction, [tnear, tfar], mask all ones
 * (Debian's Embree is built with ray masks: a zero mask hits nothing), no hit yet.
 * \param[out] rayhit the query
 * \param[in] origin ray origin (x, y, z)
 * \param[in] direction unit ray direction (x, y, z)
 * \param[in] tnear start of the searched interval
 * \param[in] tfar end of the searched interval */
void initRayHit (RTCRayHit& rayhit, const float origin[3], const float direction[3], float tnear, float tfar);

} // namespace embree
} // namespace grasp_envelope
} // namespace pcl
