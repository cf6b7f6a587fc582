// Whole files as bytes, and the CRC-32 that file formats guard their payload with: for tests
// that craft, damage or compare files.
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace pcl_ge_test
{

/** \brief The bytes of \a path (empty when it cannot be read). */
inline std::string
readBytes (const std::filesystem::path& path)
{
  std::ifstream f (path, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf ();
  return s.str ();
}

/** \brief Writes \a bytes to \a path, replacing it. */
inline void
writeBytes (const std::filesystem::path& path, const std::string& bytes)
{
  std::ofstream f (path, std::ios::binary);
  f << bytes;
}

/** \brief CRC-32 (IEEE 802.3, reflected, as zlib and boost::crc_32_type), written out here from
 * the polynomial so that crafted files do not depend on the code that checks them. */
inline std::uint32_t
crc32 (const std::string& data)
{
  std::uint32_t c = 0xffffffffu;
  for (unsigned char b : data)
  {
    c ^= b;
    for (int k = 0; k < 8; ++k)
      c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
  }
  return ~c;
}

} // namespace pcl_ge_test
