#include <pcl_grasp_envelope/common/error.h>

#include <pcl/console/print.h>

bool
pcl::grasp_envelope::reportError (const char* where, const std::string& message, std::string* error)
{
  PCL_ERROR ("[%s] %s\n", where, message.c_str ());
  if (error)
    *error = message;
  return false;
}
