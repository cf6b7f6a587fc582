#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/common/memory_budget.h>
#include <pcl_grasp_envelope/io/depth_image.h>
#include <pcl_grasp_envelope/io/impl/depth_image.hpp>

#include <pcl/point_types.h>

#include <cerrno>
#include <csetjmp>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <png.h>

// libpng rather than VTK's vtkPNGReader: it is a direct dependency of PCL's io already, reads
// 16-bit grayscale losslessly with no intermediate vtkImageData copy, and reports truncated or
// corrupt files through its error callback, which we turn into a message (not a crash).

namespace
{

struct PNGErrorState
{
  std::jmp_buf jump;
  char message[256] = {0};
};

void
pngError (png_structp png, png_const_charp msg)
{
  auto* state = static_cast<PNGErrorState*> (png_get_error_ptr (png));
  std::snprintf (state->message, sizeof (state->message), "%s", msg);
  std::longjmp (state->jump, 1);
}

void
pngWarning (png_structp, png_const_charp)
{
  // Benign (e.g. unknown ancillary chunks); errors go through pngError.
}

struct FileCloser
{
  void operator() (std::FILE* f) const
  {
    if (f)
      std::fclose (f);
  }
};

// The libpng parts live in functions without C++ objects that need destruction between
// setjmp and longjmp (jumping over destructors is undefined behaviour).
bool
readPNGRows (std::FILE* file, PNGErrorState& state, int& width, int& height, int& bit_depth, int& color_type,
             std::uint16_t* (*allocate) (void*, int, int), void* user)
{
  png_structp png = png_create_read_struct (PNG_LIBPNG_VER_STRING, &state, pngError, pngWarning);
  if (!png)
  {
    std::snprintf (state.message, sizeof (state.message), "out of memory");
    return false;
  }
  png_infop info = png_create_info_struct (png);
  png_bytep* volatile rows = nullptr; // volatile: changed after setjmp, read after longjmp
  if (!info || setjmp (state.jump))
  {
    std::free (rows);
    png_destroy_read_struct (&png, info ? &info : nullptr, nullptr);
    if (state.message[0] == 0)
      std::snprintf (state.message, sizeof (state.message), "out of memory");
    return false;
  }
  png_init_io (png, file);
  png_read_info (png, info);
  width = static_cast<int> (png_get_image_width (png, info));
  height = static_cast<int> (png_get_image_height (png, info));
  bit_depth = png_get_bit_depth (png, info);
  color_type = png_get_color_type (png, info);
  if (bit_depth != 16 || color_type != PNG_COLOR_TYPE_GRAY)
  {
    png_destroy_read_struct (&png, &info, nullptr);
    return true; // the caller reports the format
  }
  // PNG stores 16-bit samples big-endian; ask for host (little-endian) order.
  png_set_swap (png);
  png_set_interlace_handling (png); // Adam7 files are de-interlaced by png_read_image
  png_read_update_info (png, info);
  std::uint16_t* pixels = allocate (user, width, height);
  if (!pixels)
  {
    png_destroy_read_struct (&png, &info, nullptr);
    std::snprintf (state.message, sizeof (state.message), "out of memory for the image");
    return false;
  }
  rows = static_cast<png_bytep*> (std::malloc (sizeof (png_bytep) * static_cast<std::size_t> (height)));
  if (!rows)
    png_error (png, "out of memory for row pointers");
  for (int v = 0; v < height; ++v)
    rows[v] = reinterpret_cast<png_bytep> (pixels + static_cast<std::size_t> (v) * width);
  png_read_image (png, rows);
  png_read_end (png, nullptr);
  std::free (rows);
  png_destroy_read_struct (&png, &info, nullptr);
  return true;
}

bool
writePNGRows (std::FILE* file, PNGErrorState& state, const std::uint16_t* pixels, int width, int height)
{
  png_structp png = png_create_write_struct (PNG_LIBPNG_VER_STRING, &state, pngError, pngWarning);
  if (!png)
  {
    std::snprintf (state.message, sizeof (state.message), "out of memory");
    return false;
  }
  png_infop info = png_create_info_struct (png);
  if (!info || setjmp (state.jump))
  {
    png_destroy_write_struct (&png, info ? &info : nullptr);
    if (state.message[0] == 0)
      std::snprintf (state.message, sizeof (state.message), "out of memory");
    return false;
  }
  png_init_io (png, file);
  png_set_IHDR (png, info, static_cast<png_uint_32> (width), static_cast<png_uint_32> (height), 16,
                PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
                PNG_FILTER_TYPE_DEFAULT);
  png_write_info (png, info);
  png_set_swap (png);
  for (int v = 0; v < height; ++v)
    png_write_row (png, reinterpret_cast<png_const_bytep> (pixels + static_cast<std::size_t> (v) * width));
  png_write_end (png, info);
  png_destroy_write_struct (&png, &info);
  return true;
}

} // namespace

bool
pcl::readDepthPNG (const std::string& path, RawDepthImage& image, std::string* error)
{
  const char* where = "pcl::readDepthPNG";
  std::unique_ptr<std::FILE, FileCloser> file (std::fopen (path.c_str (), "rb"));
  if (!file)
    return grasp_envelope::reportError (
      where, "cannot open the depth PNG " + path + ": " + std::strerror (errno), error);
  unsigned char signature[8];
  if (std::fread (signature, 1, 8, file.get ()) != 8 || png_sig_cmp (signature, 0, 8) != 0)
    return grasp_envelope::reportError (where, path + " is not a PNG file (bad signature)", error);
  std::rewind (file.get ());

  PNGErrorState state;
  int width = 0, height = 0, bit_depth = 0, color_type = 0;
  // The size the header declares is checked before the image is allocated: against the file
  // (deflate packs at most 1032 bytes into one, so a 1 KB file cannot hold 60000 x 60000
  // pixels) and against the memory budget (the image and the cloud made of it, 48 bytes a point).
  struct Target
  {
    RawDepthImage image;
    std::string path, why;
    double file_bytes = 0.0;
  } target;
  std::error_code ec;
  target.path = path;
  target.file_bytes = static_cast<double> (std::filesystem::file_size (path, ec));
  auto allocate = [] (void* user, int w, int h) -> std::uint16_t*
  {
    auto* t = static_cast<Target*> (user);
    const double pixels = static_cast<double> (w) * h;
    const std::string size = std::to_string (w) + " x " + std::to_string (h);
    if (t->file_bytes * 1032.0 < pixels * 2.0)
    {
      t->why = t->path + " declares " + size + " pixels, more than its "
               + std::to_string (static_cast<long long> (t->file_bytes))
               + " bytes can hold (corrupt or crafted)";
      return nullptr;
    }
    if (!grasp_envelope::checkMemoryEstimate (pixels * (2.0 + 48.0), 0,
                                              "the " + size + " depth image " + t->path, "", &t->why))
      return nullptr;
    try
    {
      t->image = RawDepthImage (w, h);
    }
    catch (const std::bad_alloc&)
    {
      return nullptr;
    }
    return t->image.data.data ();
  };
  const bool read = readPNGRows (file.get (), state, width, height, bit_depth, color_type, allocate, &target);
  RawDepthImage& result = target.image;
  if (!read && !target.why.empty ())
    return grasp_envelope::reportError (where, target.why, error);
  if (!read)
    return grasp_envelope::reportError (where, "corrupt or truncated PNG " + path + ": " + state.message,
                                        error);
  if (bit_depth != 16 || color_type != PNG_COLOR_TYPE_GRAY)
    return grasp_envelope::reportError (where,
                                        path + " is not a 16-bit grayscale PNG (bit depth "
                                          + std::to_string (bit_depth) + ", color type "
                                          + std::to_string (color_type) + "); depth images must be 16-bit",
                                        error);
  image = std::move (result);
  return true;
}

bool
pcl::writeDepthPNG (const std::string& path, const RawDepthImage& image, std::string* error)
{
  const char* where = "pcl::writeDepthPNG";
  if (image.width <= 0 || image.height <= 0
      || image.data.size () != static_cast<std::size_t> (image.width) * image.height)
    return grasp_envelope::reportError (
      where, "cannot write an empty depth image or one whose data does not match its size", error);
  std::unique_ptr<std::FILE, FileCloser> file (std::fopen (path.c_str (), "wb"));
  if (!file)
    return grasp_envelope::reportError (where, "cannot create " + path + ": " + std::strerror (errno), error);
  PNGErrorState state;
  if (!writePNGRows (file.get (), state, image.data.data (), image.width, image.height))
    return grasp_envelope::reportError (where, "writing the PNG " + path + " failed: " + state.message,
                                        error);
  if (std::fclose (file.release ()) != 0)
    return grasp_envelope::reportError (where, "write error on " + path, error);
  return true;
}

#define PCL_GE_INSTANTIATE_DEPTH_IMAGE(T)                                                                    \
  template bool pcl::depthImageToCloud<T> (const RawDepthImage&, const CameraIntrinsics&, float,             \
                                           pcl::PointCloud<T>&, std::string*);                               \
  template bool pcl::depthImageToCloud<T> (const RawDepthImage&, const CameraIntrinsics&, float,             \
                                           pcl::PointCloud<T>&, float, std::string*);                        \
  template bool pcl::cloudToDepthImage<T> (const pcl::PointCloud<T>&, float, RawDepthImage&, std::string*);
PCL_GE_INSTANTIATE_DEPTH_IMAGE (pcl::PointXYZ)
PCL_GE_INSTANTIATE_DEPTH_IMAGE (pcl::PointXYZRGB)
PCL_GE_INSTANTIATE_DEPTH_IMAGE (pcl::PointXYZRGBA)
PCL_GE_INSTANTIATE_DEPTH_IMAGE (pcl::PointXYZRGBL)
PCL_GE_INSTANTIATE_DEPTH_IMAGE (pcl::PointXYZL)
