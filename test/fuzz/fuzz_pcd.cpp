// libFuzzer target: the PCD entry points the project wraps: readPCDFileInfo() (header preflight
// and PCL's readHeader) and checkPCDFileData() (data against header, under a memory budget);
// a file both accept is read by PCL's PCDReader, as the frame readers and pcl_ge_extract do.
#include <pcl_grasp_envelope/io/pcd_inspection.h>

#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>

#include "fuzz_input.h"

extern "C" int
LLVMFuzzerTestOneInput (const std::uint8_t* data, std::size_t size)
{
  const std::string path = pcl_ge_fuzz::writeInput ("cloud.pcd", data, size);
  pcl::PCDFileInfo info;
  std::string error;
  if (!pcl::readPCDFileInfo (path, info, &error))
    return 0;
  info.fieldString ();
  info.pointBytes ();
  if (!pcl::checkPCDFileData (info, std::size_t (64) << 20, &error))
    return 0;
  pcl::PCLPointCloud2 blob;
  pcl::PCDReader reader;
  reader.read (path, blob);
  return 0;
}
