#pragma once

#include <string>
#include <vector>

namespace pcl
{

/** \brief What a PCD file's header says: fields, size, organization, encoding. */
struct PCDFileInfo
{
  std::string path;
  std::vector<std::string> fields; ///< field names in file order (e.g. "x", "y", "z", "rgba")
  unsigned width = 0;
  unsigned height = 0;
  std::string data_encoding; ///< "ascii", "binary" or "binary_compressed"
  int version = 0;           ///< PCL's PCD version code from PCDReader::readHeader
  bool organized () const { return height > 1; }
  /** \brief Fields joined with spaces ("x y z rgba"). */
  std::string fieldString () const;
};

/** \brief Reads the header of a PCD file (not the data) with pcl::PCDReader.
 * \return false with a reason in \a why when the file is missing or its header is invalid. */
bool readPCDFileInfo (const std::string& path, PCDFileInfo& info, std::string* why = nullptr);

/** \brief All *.pcd files under \a root, recursively, sorted. */
std::vector<std::string> findPCDFiles (const std::string& root);

} // namespace pcl
