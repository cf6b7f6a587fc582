// pcl_ge_inspect: prints the header of PCD files (fields, size, organized or not) and, for
// organized clouds, the pinhole intrinsics implied by the points.
#include <pcl_grasp_envelope/common/camera_intrinsics.h>
#include <pcl_grasp_envelope/io/pcd_inspection.h>

#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <boost/program_options.hpp>

#include <filesystem>
#include <iomanip>
#include <iostream>

#include "common/program_options.h"

namespace po = boost::program_options;

int
main (int argc, char** argv)
{
  std::vector<std::string> inputs;
  po::options_description opts (
    "pcl_ge_inspect [PATH...]: describe PCD files (a directory is searched recursively;\n"
    "default: the shared data root " PCL_GE_DEFAULT_DATA ")\nOptions");
  opts.add_options () ("help,h", "this help") ("input", po::value (&inputs), "PCD file or directory");
  po::positional_options_description pos;
  pos.add ("input", -1);
  po::variables_map vm;
  if (!pcl::grasp_envelope::apps::parseCommandLine ("pcl_ge_inspect", argc, argv, opts, vm, &pos))
    return pcl::grasp_envelope::apps::kUsageError;
  if (vm.count ("help"))
  {
    std::cout << opts << "\n";
    return 0;
  }
  if (inputs.empty ())
    inputs.push_back (PCL_GE_DEFAULT_DATA);

  std::vector<std::string> files;
  for (const auto& in : inputs)
  {
    if (std::filesystem::is_directory (in))
    {
      const auto found = pcl::findPCDFiles (in);
      files.insert (files.end (), found.begin (), found.end ());
    }
    else if (std::filesystem::is_regular_file (in))
      files.push_back (in);
    else
    {
      std::cerr << "pcl_ge_inspect: no such file or directory: " << in << "\n";
      return 1;
    }
  }
  if (files.empty ())
  {
    std::cerr << "pcl_ge_inspect: no PCD files found\n";
    return 1;
  }
  int failures = 0;
  std::cout << std::left << std::setw (64) << "file" << std::setw (20) << "fields" << std::setw (12) << "size"
            << "intrinsics (fx fy cx cy, rms px)\n";
  for (const auto& f : files)
  {
    pcl::PCDFileInfo info;
    std::string why;
    if (!pcl::readPCDFileInfo (f, info, &why))
    {
      std::cout << f << ": " << why << "\n";
      ++failures;
      continue;
    }
    std::string intr = "-";
    if (info.organized ())
    {
      pcl::PointCloud<pcl::PointXYZ> cloud;
      pcl::CameraIntrinsics k;
      float rms = 0.f;
      if (pcl::io::loadPCDFile (f, cloud) != 0)
      {
        intr = "load failed";
        ++failures;
      }
      else if (pcl::estimateIntrinsicsFromOrganizedCloud (cloud, k, &why, &rms))
      {
        std::ostringstream s;
        s << std::fixed << std::setprecision (1) << k.fx << " " << k.fy << " " << k.cx << " " << k.cy << ", "
          << std::setprecision (3) << rms;
        intr = s.str ();
      }
      else
        intr = why;
    }
    std::string name = std::filesystem::path (f).filename ().string ();
    std::cout << std::setw (64) << name << std::setw (20) << info.fieldString () << std::setw (12)
              << (std::to_string (info.width) + "x" + std::to_string (info.height)) << intr << "\n";
  }
  return failures ? 1 : 0;
}
