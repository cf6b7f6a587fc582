#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace pcl
{

/** \brief What a PCD file's header says: fields, size, organization, encoding. */
struct PCDFileInfo
{
  std::string path;                    ///< the file the header was read from
  std::vector<std::string> fields;     ///< field names in file order (e.g. "x", "y", "z", "rgba")
  std::vector<std::uint8_t> datatypes; ///< each field's pcl::PCLPointField::PointFieldTypes
  std::vector<unsigned> counts;        ///< each field's COUNT (elements per point)
  unsigned width = 0;                  ///< WIDTH: points per row (all points when unorganized)
  unsigned height = 0;                 ///< HEIGHT: rows (1 when unorganized)
  std::string data_encoding;           ///< "ascii", "binary" or "binary_compressed"
  int version = 0;                     ///< PCL's PCD version code from PCDReader::readHeader
  std::size_t data_offset = 0;         ///< byte offset of the data after the header
  /** \brief True for an organized cloud (more than one row). */
  bool organized () const { return height > 1; }
  /** \brief Fields joined with spaces ("x y z rgba"). */
  std::string fieldString () const;
  /** \brief The index of the field \a name, or -1. */
  int fieldIndex (const std::string& name) const;
  /** \brief Bytes per point (sum of size × count over the fields). */
  std::size_t pointBytes () const;
};

/** \brief The name of a pcl::PCLPointField datatype ("float32", "uint32", ...). */
std::string pcdDatatypeName (std::uint8_t datatype);

/** \brief Reads the header of a PCD file (not the data) with pcl::PCDReader.
 *
 * \param[in] path the PCD file
 * \param[out] info what the header says; unchanged on failure
 * \param[out] error receives the reason when not null: the file is missing, does not begin with
 * a PCD header (VERSION or FIELDS after comments) or its header is invalid or has no fields
 * \return false on failure, logged with reportError()
 */
bool readPCDFileInfo (const std::string& path, PCDFileInfo& info, std::string* error = nullptr);

/** \brief Checks a PCD file's data against its header before it is loaded: the points
 * declared fit the memory budget (\a budget_bytes, 0: grasp_envelope::defaultMemoryBudgetBytes())
 * and the file (a binary file holds every point; a compressed one its whole block); in an ASCII
 * file every data line holds exactly one number per field element, each a number of its field's
 * type, and there are as many lines as points. PCL's reader skips or zero-fills what this
 * refuses.
 * \param[in] info the file's header, from readPCDFileInfo()
 * \param[in] budget_bytes the memory budget for the loaded cloud
 * \param[out] error the reason (file, line, what is wrong) when not null
 * \return false, logged with reportError(), when the data does not match the header */
bool checkPCDFileData (const PCDFileInfo& info, std::size_t budget_bytes = 0, std::string* error = nullptr);

/** \brief All *.pcd files under \a root, recursively, sorted; none when \a root is not a
 * directory. */
std::vector<std::string> findPCDFiles (const std::string& root);

} // namespace pcl
