// pcl_ge_viewer: shows a scene mesh, the target primitive and the grasp envelopes of an
// envelope JSON (format pcl_grasp_envelope/1) in a PCLVisualizer window, or renders them
// off-screen to a PNG with --screenshot.
#include <pcl_grasp_envelope/common/atomic_file.h>
#include <pcl_grasp_envelope/visualization/grasp_envelope_visualizer.h>

#include <pcl/console/print.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>

#include <boost/program_options.hpp>

#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "common/program_options.h"

namespace po = boost::program_options;

namespace
{

bool
readableFile (const std::string& path, const char* what)
{
  std::error_code ec;
  if (!std::filesystem::exists (path, ec))
  {
    std::cerr << "pcl_ge_viewer: " << what << " " << path << " does not exist\n";
    return false;
  }
  if (!std::filesystem::is_regular_file (path, ec))
  {
    std::cerr << "pcl_ge_viewer: " << what << " " << path << " is not a regular file\n";
    return false;
  }
  return true;
}

} // namespace

int
main (int argc, char** argv)
{
  std::string mesh_path, envelope_path, cloud_path, screenshot_path;
  int rank = -1;
  std::vector<int> sample;
  int width = 1280, height = 960;
  std::size_t max_glyphs = 24;

  po::options_description options ("pcl_ge_viewer: grasp envelopes over a scene mesh (PCLVisualizer)\n\n"
                                   "Keys: '.' / ',' next / previous envelope, ']' / '[' next / previous "
                                   "sample, 'h' PCLVisualizer's keys, 'q' quit.\n\nOptions");
  options.add_options () ("help,h", "show this help") (
    "mesh", po::value<std::string> (&mesh_path),
    "scene mesh (PLY), map frame; colored by its per-vertex 'label' (instance) or its colors") (
    "envelope", po::value<std::string> (&envelope_path),
    "envelope JSON (format pcl_grasp_envelope/1), as pcl_ge_pipeline writes it") (
    "cloud", po::value<std::string> (&cloud_path), "optional point cloud (PCD) to show as well, map frame") (
    "envelope-rank", po::value<int> (&rank), "envelope to show first, by its rank (default: the best)") (
    "sample", po::value<std::vector<int>> (&sample)->multitoken (),
    "i j k: grid index of the sample whose glyph and footprint to show (default: the envelope's centre "
    "member)") (
    "screenshot", po::value<std::string> (&screenshot_path),
    "render off-screen to this PNG and exit (needs an X server; use xvfb-run on headless machines)") (
    "width", po::value<int> (&width)->default_value (1280), "image / window width, pixels") (
    "height", po::value<int> (&height)->default_value (960),
    "image / window height, pixels") ("max-glyphs", po::value<std::size_t> (&max_glyphs)->default_value (24),
                                      "member glyphs drawn per envelope at most");

  po::variables_map vm;
  if (!pcl::grasp_envelope::apps::parseCommandLine ("pcl_ge_viewer", argc, argv, options, vm))
    return pcl::grasp_envelope::apps::kUsageError;
  if (vm.count ("help"))
  {
    std::cout << options
              << "\nExample:\n  pcl_ge_viewer --mesh out/mesh.ply --envelope out/envelope.json"
                 " --screenshot out/view.png\n";
    return 0;
  }
  if (mesh_path.empty () && envelope_path.empty ())
  {
    std::cerr << "pcl_ge_viewer: give --mesh and/or --envelope (see --help)\n";
    return 2;
  }
  if (vm.count ("envelope-rank") && rank < 0)
  {
    std::cerr << "pcl_ge_viewer: --envelope-rank must be >= 0\n";
    return 2;
  }
  if (vm.count ("sample") && sample.size () != 3)
  {
    std::cerr << "pcl_ge_viewer: --sample takes three grid indices i j k, got " << sample.size () << "\n";
    return 2;
  }
  if (vm.count ("sample") && envelope_path.empty ())
  {
    std::cerr << "pcl_ge_viewer: --sample needs --envelope\n";
    return 2;
  }
  if (width < 16 || height < 16 || width > 8192 || height > 8192)
  {
    std::cerr << "pcl_ge_viewer: --width / --height must lie in [16, 8192]\n";
    return 2;
  }
  pcl::grasp_envelope::apps::OptionChecks check ("pcl_ge_viewer");
  for (const int index : sample)
    check.integerAtLeast ("sample", index, 0);
  check.existingFile ("mesh", mesh_path);
  check.existingFile ("envelope", envelope_path);
  check.existingFile ("cloud", cloud_path);
  check.outputDiffers ("screenshot", screenshot_path,
                       {{"mesh", mesh_path}, {"envelope", envelope_path}, {"cloud", cloud_path}});
  if (!check.ok ())
    return check.fail ();
  // Checked before reading anything: an interactive run without a display cannot succeed.
  std::string why;
  if (screenshot_path.empty () && !pcl::GraspEnvelopeVisualizer::isDisplayAvailable (&why))
  {
    std::cerr << "pcl_ge_viewer: cannot open a window: " << why
              << "\n  (use --screenshot FILE.png to render off-screen, under xvfb-run)\n";
    return 1;
  }

  pcl::GraspEnvelopeVisualizer visualizer;
  visualizer.setImageSize (width, height);
  visualizer.setMaxGlyphs (max_glyphs);

  if (!mesh_path.empty ())
  {
    if (!readableFile (mesh_path, "mesh"))
      return 1;
    // The header's element counts against the file first: PCL's reader allocates what a header
    // declares (a 150-byte file declaring 2e9 vertices would take 13 GB).
    std::string incomplete;
    if (!pcl::grasp_envelope::checkWrittenFile (mesh_path, &incomplete))
    {
      std::cerr << "pcl_ge_viewer: cannot read the mesh " << mesh_path
                << " (not a valid PLY file): " << incomplete << "\n";
      return 1;
    }
    pcl::PolygonMesh::Ptr mesh (new pcl::PolygonMesh);
    if (pcl::io::loadPLYFile (mesh_path, *mesh) < 0)
    {
      std::cerr << "pcl_ge_viewer: cannot read the mesh " << mesh_path << " (not a valid PLY file)\n";
      return 1;
    }
    if (mesh->polygons.empty ())
      std::cerr << "pcl_ge_viewer: warning: the mesh " << mesh_path << " has no faces\n";
    visualizer.setSceneMesh (mesh);
  }

  if (!cloud_path.empty ())
  {
    if (!readableFile (cloud_path, "cloud"))
      return 1;
    pcl::PCLPointCloud2::Ptr cloud (new pcl::PCLPointCloud2);
    // Check the header first: PCL's reader does not survive every malformed file.
    {
      pcl::PCDReader reader;
      pcl::PCLPointCloud2 header;
      Eigen::Vector4f origin;
      Eigen::Quaternionf orientation;
      int version = 0, data_type = 0;
      unsigned int data_idx = 0;
      if (reader.readHeader (cloud_path, header, origin, orientation, version, data_type, data_idx) < 0
          || header.fields.empty () || header.width * header.height == 0)
      {
        std::cerr << "pcl_ge_viewer: cannot read the cloud " << cloud_path << " (not a valid PCD file)\n";
        return 1;
      }
    }
    if (pcl::io::loadPCDFile (cloud_path, *cloud) < 0)
    {
      std::cerr << "pcl_ge_viewer: cannot read the cloud " << cloud_path << " (not a valid PCD file)\n";
      return 1;
    }
    if (pcl::getFieldIndex (*cloud, "x") < 0)
    {
      std::cerr << "pcl_ge_viewer: the cloud " << cloud_path << " has no x/y/z fields\n";
      return 1;
    }
    visualizer.setCloud (cloud);
  }

  if (!envelope_path.empty ())
  {
    if (!readableFile (envelope_path, "envelope file"))
      return 1;
    if (!visualizer.loadEnvelopeFile (envelope_path))
    {
      std::cerr << "pcl_ge_viewer: cannot read the envelope file " << envelope_path << ": "
                << visualizer.getLastError () << "\n";
      return 1;
    }
    if (rank >= 0 && !visualizer.setCurrentEnvelopeByRank (rank))
    {
      std::cerr << "pcl_ge_viewer: the envelope file has no envelope of rank " << rank << "\n";
      return 1;
    }
    if (sample.size () == 3 && !visualizer.setSample ({sample[0], sample[1], sample[2]}))
    {
      std::cerr << "pcl_ge_viewer: sample (" << sample[0] << ", " << sample[1] << ", " << sample[2]
                << ") is not a member of the envelope shown\n";
      return 1;
    }
  }

  if (!screenshot_path.empty ())
  {
    // Through a temporary beside it: a failed render or write leaves an old file untouched.
    pcl::grasp_envelope::AtomicOutputSet output;
    std::string write_error;
    if (!visualizer.renderToFile (output.add (screenshot_path)) || !output.commit (&write_error))
    {
      std::cerr << "pcl_ge_viewer: could not write the screenshot " << screenshot_path
                << (write_error.empty () ? "" : ": " + write_error) << "\n";
      return 1;
    }
    std::cout << "wrote " << screenshot_path << " (" << width << " x " << height
              << "): " << visualizer.getCaption () << "\n";
    return 0;
  }
  return visualizer.spin () ? 0 : 1;
}
