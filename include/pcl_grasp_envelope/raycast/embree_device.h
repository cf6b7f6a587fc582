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

/** \brief Deleters so Embree handles live in std smart pointers. */
struct DeviceDeleter
{
  void operator() (RTCDevice d) const
  {
    if (d)
      rtcReleaseDevice (d);
  }
};
struct SceneDeleter
{
  void operator() (RTCScene s) const
  {
    if (s)
      rtcReleaseScene (s);
  }
};
struct GeometryDeleter
{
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
 * (Debian's Embree is built with ray masks: a zero mask hits nothing), no hit yet. */
void initRayHit (RTCRayHit& rayhit, const float origin[3], const float direction[3], float tnear, float tfar);

} // namespace embree
} // namespace grasp_envelope
} // namespace pcl
