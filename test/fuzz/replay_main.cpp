// The corpus replay: runs a fuzz target's LLVMFuzzerTestOneInput on every file of the folders
// (or files) given, as the normal test build's regression test of the seeds and of the inputs
// that once crashed. A crash or sanitizer report fails the test; so does an empty corpus.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput (const std::uint8_t* data, std::size_t size);

int
main (int argc, char** argv)
{
  namespace fs = std::filesystem;
  std::vector<fs::path> files;
  for (int i = 1; i < argc; ++i)
  {
    const fs::path p (argv[i]);
    if (fs::is_directory (p))
    {
      for (const auto& e : fs::recursive_directory_iterator (p))
        if (e.is_regular_file ())
          files.push_back (e.path ());
    }
    else if (fs::is_regular_file (p))
      files.push_back (p);
    else
    {
      std::fprintf (stderr, "replay: no such file or folder: %s\n", argv[i]);
      return 2;
    }
  }
  if (files.empty ())
  {
    std::fprintf (stderr, "replay: no corpus files given\n");
    return 2;
  }
  std::sort (files.begin (), files.end ());
  for (const auto& f : files)
  {
    std::ifstream in (f, std::ios::binary);
    const std::string bytes ((std::istreambuf_iterator<char> (in)), std::istreambuf_iterator<char> ());
    std::printf ("replay %s (%zu bytes)\n", f.string ().c_str (), bytes.size ());
    std::fflush (stdout);
    LLVMFuzzerTestOneInput (reinterpret_cast<const std::uint8_t*> (bytes.data ()), bytes.size ());
  }
  std::printf ("replayed %zu inputs\n", files.size ());
  return 0;
}
