#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/io/pcd_inspection.h>

#include <pcl/io/pcd_io.h>

#include <algorithm>
#include <filesystem>

std::string
pcl::PCDFileInfo::fieldString () const
{
  std::string s;
  for (const auto& f : fields)
    s += (s.empty () ? "" : " ") + f;
  return s;
}

bool
pcl::readPCDFileInfo (const std::string& path, PCDFileInfo& info, std::string* error)
{
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_regular_file (path, ec))
    return grasp_envelope::reportError ("pcl::readPCDFileInfo", "no such file: " + path, error);
  pcl::PCDReader reader;
  pcl::PCLPointCloud2 header;
  Eigen::Vector4f origin;
  Eigen::Quaternionf orientation;
  int version = 0, data_type = 0;
  unsigned int data_idx = 0;
  if (reader.readHeader (path, header, origin, orientation, version, data_type, data_idx) != 0)
    return grasp_envelope::reportError ("pcl::readPCDFileInfo", "invalid PCD header in " + path, error);
  info = PCDFileInfo ();
  info.path = path;
  for (const auto& f : header.fields)
    info.fields.push_back (f.name);
  info.width = header.width;
  info.height = header.height;
  info.version = version;
  info.data_encoding = data_type == 0 ? "ascii" : data_type == 1 ? "binary" : "binary_compressed";
  return true;
}

std::vector<std::string>
pcl::findPCDFiles (const std::string& root)
{
  namespace fs = std::filesystem;
  std::vector<std::string> files;
  std::error_code ec;
  if (!fs::is_directory (root, ec))
    return files;
  for (auto it = fs::recursive_directory_iterator (root, ec);
       !ec && it != fs::recursive_directory_iterator (); it.increment (ec))
    if (it->is_regular_file () && it->path ().extension () == ".pcd")
      files.push_back (it->path ().string ());
  std::sort (files.begin (), files.end ());
  return files;
}
