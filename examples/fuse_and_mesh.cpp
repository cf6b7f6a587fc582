// "Fuse a depth folder and mesh it": every 16-bit depth PNG of a folder (with its
// X.intrinsics.txt or camera-N.intrinsics.txt, and X.pose.txt camera-to-map poses when present)
// is integrated into a sparse TSDF volume, which is meshed by marching cubes and written as PLY.
//
//   fuse_and_mesh DEPTH_DIR OUT.ply [VOXEL_M] [DEPTH_SCALE]
#include <pcl_grasp_envelope/io/frame_source.h>
#include <pcl_grasp_envelope/tsdf/sparse_tsdf_volume.h>
#include <pcl_grasp_envelope/tsdf/tsdf_mesher.h>

#include <cstdlib>
#include <iostream>

int
main (int argc, char** argv)
{
  if (argc < 3)
  {
    std::cerr << "usage: " << argv[0] << " DEPTH_DIR OUT.ply [VOXEL_M] [DEPTH_SCALE]\n";
    return 2;
  }
  const float voxel = argc > 3 ? std::strtof (argv[3], nullptr) : 0.005f;
  const float depth_scale = argc > 4 ? std::strtof (argv[4], nullptr) : 1000.f; // raw units per metre

  auto source = pcl::SequenceFrameSource::depthDirectory (argv[1], depth_scale);
  if (!source->open ())
  {
    std::cerr << source->getLastError () << "\n";
    return 1;
  }
  pcl::SparseTSDFVolume::Parameters parameters;
  parameters.voxel_size = voxel;
  parameters.truncation_distance = 4.f * voxel;
  auto volume = std::make_shared<pcl::SparseTSDFVolume> (parameters);
  pcl::SensorFrame frame;
  std::size_t fused = 0;
  while (source->next (frame))
  {
    volume->setInputCloud<pcl::PointXYZRGBL> (frame.cloud);
    volume->setIntrinsics (frame.intrinsics);
    volume->setSensorPose (frame.camera_to_map);
    if (volume->integrate ())
      ++fused;
    else
      std::cerr << "skipped " << frame.source_path << ": " << volume->getLastError () << "\n";
  }
  if (!source->getLastError ().empty ())
  {
    std::cerr << source->getLastError () << "\n";
    return 1;
  }
  pcl::TSDFMesher mesher;
  mesher.setInputVolume (volume);
  mesher.update ();
  pcl::PolygonMesh mesh;
  mesher.getMesh (mesh);
  std::string error;
  if (!pcl::saveMesh (argv[2], mesh, &error))
  {
    std::cerr << error << "\n";
    return 1;
  }
  std::cout << "fused " << fused << " frames into " << volume->numBlocks () << " blocks; mesh of "
            << mesh.polygons.size () << " triangles written to " << argv[2] << "\n";
  return fused > 0 ? 0 : 1;
}
