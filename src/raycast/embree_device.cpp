#include <pcl_grasp_envelope/raycast/embree_device.h>

#include <pcl/exceptions.h>

#include <limits>
#include <mutex>
#include <pmmintrin.h>
#include <xmmintrin.h>

std::string
pcl::grasp_envelope::embree::lastError (RTCDevice device)
{
  switch (rtcGetDeviceError (device))
  {
  case RTC_ERROR_NONE:
    return "no error";
  case RTC_ERROR_UNKNOWN:
    return "unknown error";
  case RTC_ERROR_INVALID_ARGUMENT:
    return "invalid argument";
  case RTC_ERROR_INVALID_OPERATION:
    return "invalid operation";
  case RTC_ERROR_OUT_OF_MEMORY:
    return "out of memory";
  case RTC_ERROR_UNSUPPORTED_CPU:
    return "unsupported CPU";
  case RTC_ERROR_CANCELLED:
    return "cancelled";
  }
  return "unrecognized error";
}

pcl::grasp_envelope::embree::DevicePtr
pcl::grasp_envelope::embree::createDevice (const char* config)
{
  RTCDevice device = rtcNewDevice (config);
  if (!device)
    throw pcl::PCLException ("Embree: rtcNewDevice failed: " + lastError (nullptr), __FILE__, __func__,
                             __LINE__);
  return DevicePtr (device, DeviceDeleter ());
}

pcl::grasp_envelope::embree::DevicePtr
pcl::grasp_envelope::embree::defaultDevice ()
{
  static std::mutex mutex;
  static DevicePtr device;
  std::lock_guard<std::mutex> lock (mutex);
  if (!device)
    device = createDevice (nullptr);
  return device;
}

pcl::grasp_envelope::embree::ScopedDenormalsOff::ScopedDenormalsOff () : saved_csr_ (_mm_getcsr ())
{
  _MM_SET_FLUSH_ZERO_MODE (_MM_FLUSH_ZERO_ON);
  _MM_SET_DENORMALS_ZERO_MODE (_MM_DENORMALS_ZERO_ON);
}

pcl::grasp_envelope::embree::ScopedDenormalsOff::~ScopedDenormalsOff ()
{
  _mm_setcsr (saved_csr_);
}

void
pcl::grasp_envelope::embree::initRayHit (RTCRayHit& rh, const float o[3], const float d[3], float tnear,
                                         float tfar)
{
  rh.ray.org_x = o[0];
  rh.ray.org_y = o[1];
  rh.ray.org_z = o[2];
  rh.ray.dir_x = d[0];
  rh.ray.dir_y = d[1];
  rh.ray.dir_z = d[2];
  rh.ray.tnear = tnear;
  rh.ray.tfar = tfar;
  rh.ray.time = 0.f;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
}
