// Shared by the libFuzzer targets test/fuzz/fuzz_*.cpp: the input as a file (the parsers read
// paths), CRC repair for the formats guarded by a CRC-32, and quiet logging.
#pragma once

#include <pcl/console/print.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <unistd.h>

namespace pcl_ge_fuzz
{

/** \brief A folder of this process for the inputs written as files (created on first use). */
inline const std::filesystem::path&
scratchFolder ()
{
  static const std::filesystem::path folder = []
  {
    const char* tmp = std::getenv ("TMPDIR");
    std::filesystem::path p
      = std::filesystem::path (tmp && *tmp ? tmp : "/tmp") / ("pcl_ge_fuzz_" + std::to_string (::getpid ()));
    std::filesystem::create_directories (p);
    // every rejected input would print a PCL_ERROR line: keep the fuzzer's output readable
    // (PCL_GE_FUZZ_VERBOSE=1 keeps the messages, to see why an input is rejected)
    const char* verbose = std::getenv ("PCL_GE_FUZZ_VERBOSE");
    if (!verbose || std::string (verbose) != "1")
      pcl::console::setVerbosityLevel (pcl::console::L_ALWAYS);
    return p;
  }();
  // registered once the folder exists, so that it runs before the folder's destructor
  static const bool removed_at_exit = std::atexit (
                                        []
                                        {
                                          std::error_code ec;
                                          std::filesystem::remove_all (scratchFolder (), ec);
                                        })
                                      == 0;
  (void)removed_at_exit;
  return folder;
}

/** \brief Writes \a size bytes at \a data to the file \a name in scratchFolder(); its path. */
inline std::string
writeInput (const std::string& name, const std::uint8_t* data, std::size_t size)
{
  const std::string path = (scratchFolder () / name).string ();
  if (std::FILE* f = std::fopen (path.c_str (), "wb"))
  {
    if (size > 0)
      std::fwrite (data, 1, size, f);
    std::fclose (f);
  }
  return path;
}

/** \brief Zlib's CRC-32 (polynomial 0xEDB88320 reflected, initial and final XOR 0xFFFFFFFF). */
inline std::uint32_t
crc32 (const std::uint8_t* data, std::size_t size)
{
  std::uint32_t c = 0xffffffffu;
  for (std::size_t i = 0; i < size; ++i)
  {
    c ^= data[i];
    for (int k = 0; k < 8; ++k)
      c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
  }
  return c ^ 0xffffffffu;
}

/** \brief \a bytes with its last four bytes replaced by the little-endian CRC-32 of the bytes
 * before them, so that mutations reach the checks behind a format's CRC (a file shorter than
 * four bytes is returned as it is). */
inline std::string
withRepairedCRC (const std::uint8_t* data, std::size_t size)
{
  std::string bytes (reinterpret_cast<const char*> (data), size);
  if (size < 4)
    return bytes;
  const std::uint32_t c = crc32 (data, size - 4);
  for (int i = 0; i < 4; ++i)
    bytes[size - 4 + i] = static_cast<char> ((c >> (8 * i)) & 0xffu);
  return bytes;
}

} // namespace pcl_ge_fuzz
