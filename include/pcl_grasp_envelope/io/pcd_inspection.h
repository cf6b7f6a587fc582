#pragma once

#include <string>
#include <vector>

namespace pcl
{

/** \brief What a PCD file's header says: fields, size, organization, encoding. */
struct PCDFileInfo
{
  std::string path;                ///< the file the header was read from
  std::vector<std::string> fields; ///< field names in file order (e.g. "x", "y", "z", "rgba")
  unsigned width = 0;              ///< WIDTH: points per row (all points when unorganized)
  unsigned height = 0;             ///< HEIGHT: rows (1 when unorganized)
  std::string data_encoding;       ///< "ascii", "binary" or "binary_compressed"
  int version = 0;                 ///< PCL's PCD version code from PCDReader::readHeader
  /** \brief True for an organized cloud (more than one row). */
  bool organized () const { return height > 1; }
  /** \brief Fields joined with spaces ("x y z rgba"). */
  std::string fieldString () const;
};

/** \brief Reads the header of a PCD file (not the data) with pcl::PCDReader.
 *
 * \param[in] path the PCD file
 * \param[out] info what the header says; unchanged on failure
 * \param[out] error receives the reason when not null: the file is missing or its header is
 * invalid
 * \return false on failure, logged with reportError()
 */
bool readPCDFileInfo (const std::string& path, PCDFileInfo& info, std::string* error = nullptr);

/** \brief All *.pcd files under \a root, recursively, sorted; none when \a root is not a
 * directory. */
std::vector<std::string> findPCDFiles (const std::string& root);

} // namespace pcl
