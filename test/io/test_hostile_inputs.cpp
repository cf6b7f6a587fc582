// The io readers on crafted files: sizes a header declares are checked against the file and the
// memory budget before anything is allocated, and PCD data that PCL's reader would skip or
// zero-fill is refused with the line and the field.
#include <pcl_grasp_envelope/io/depth_image.h>
#include <pcl_grasp_envelope/io/frame_sequence.h>
#include <pcl_grasp_envelope/io/intrinsics_io.h>
#include <pcl_grasp_envelope/io/pcd_inspection.h>
#include <pcl_grasp_envelope/io/pose_io.h>

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "support/file_bytes.h"
#include "support/test_data_path.h"

namespace fs = std::filesystem;

namespace
{

void
putBE (std::string& s, std::uint32_t v)
{
  for (int i = 3; i >= 0; --i)
    s.push_back (static_cast<char> ((v >> (8 * i)) & 0xff));
}

std::string
chunk (const std::string& type, const std::string& body)
{
  std::string c;
  putBE (c, static_cast<std::uint32_t> (body.size ()));
  c += type + body;
  putBE (c, pcl_ge_test::crc32 (type + body));
  return c;
}

// A PNG of a valid 16-bit grayscale IHDR declaring \a w x \a h and a tiny IDAT.
std::string
pngDeclaring (std::uint32_t w, std::uint32_t h)
{
  std::string ihdr;
  putBE (ihdr, w);
  putBE (ihdr, h);
  ihdr += std::string ("\x10\x00\x00\x00\x00", 5); // bit depth 16, gray, deflate, filter 0, no interlace
  // A stored-deflate zlib stream of 16 zero bytes: far too little for the image.
  const std::string idat = std::string ("\x78\x01\x01\x10\x00\xef\xff", 7) + std::string (16, '\0')
                           + std::string ("\x00\x10\x00\x01", 4);
  return std::string ("\x89PNG\r\n\x1a\n", 8) + chunk ("IHDR", ihdr) + chunk ("IDAT", idat)
         + chunk ("IEND", "");
}

std::string
write (const std::string& dir, const std::string& name, const std::string& bytes)
{
  const std::string p = (fs::path (dir) / name).string ();
  std::ofstream f (p, std::ios::binary);
  f << bytes;
  return p;
}

} // namespace

TEST (HostileInputs, DepthPngDeclaringAHugeImageIsRefusedBeforeAllocating)
{
  const std::string dir = pcl_ge_test::scratchDirectory ("hostile_inputs", "png");
  const std::string huge = write (dir, "huge.png", pngDeclaring (60000, 60000));
  ASSERT_LT (fs::file_size (huge), 200u);
  pcl::RawDepthImage image;
  std::string why;
  EXPECT_FALSE (pcl::readDepthPNG (huge, image, &why));
  EXPECT_NE (why.find ("60000 x 60000"), std::string::npos) << why;
  EXPECT_NE (why.find ("can hold"), std::string::npos) << why;
  EXPECT_EQ (image.width, 0);
  // A real 16-bit PNG round-trips, so the check does not refuse what it should read.
  pcl::RawDepthImage small (4, 3);
  for (std::size_t i = 0; i < small.data.size (); ++i)
    small.data[i] = static_cast<std::uint16_t> (1000 + i);
  const std::string ok = (fs::path (dir) / "ok.png").string ();
  ASSERT_TRUE (pcl::writeDepthPNG (ok, small, &why)) << why;
  ASSERT_TRUE (pcl::readDepthPNG (ok, image, &why)) << why;
  EXPECT_EQ (image.data, small.data);
}

TEST (HostileInputs, PcdDataThatPclWouldMisreadIsRefused)
{
  const std::string dir = pcl_ge_test::scratchDirectory ("hostile_inputs", "pcd");
  const std::string header = "VERSION .7\nFIELDS x y z label\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\n"
                             "WIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA ascii\n";
  struct Case
  {
    std::string name, data, needle;
  };
  for (const Case& c : {Case{"token", "0 0 zz 2\n1 1 1 2\n", "'zz' is not a float32"},
                        Case{"short", "0 0 1 2\n1 1\n", "2 values where"},
                        Case{"long", "0 0 1 2 7\n1 1 1 2\n", "5 values where"},
                        Case{"negative_label", "0 0 1 -2\n1 1 1 2\n", "not a uint32"},
                        Case{"missing_line", "0 0 1 2\n", "1 data lines"}})
  {
    pcl::PCDFileInfo info;
    std::string why;
    ASSERT_TRUE (pcl::readPCDFileInfo (write (dir, c.name + ".pcd", header + c.data), info, &why)) << why;
    EXPECT_FALSE (pcl::checkPCDFileData (info, 0, &why)) << c.name;
    EXPECT_NE (why.find (c.needle), std::string::npos) << c.name << ": " << why;
  }
  pcl::PCDFileInfo info;
  std::string why;
  ASSERT_TRUE (
    pcl::readPCDFileInfo (write (dir, "good.pcd", header + "0 0 1 2\nnan nan nan 2\n"), info, &why));
  EXPECT_TRUE (pcl::checkPCDFileData (info, 0, &why)) << why;
  EXPECT_EQ (info.datatypes.size (), 4u);
  EXPECT_EQ (pcl::pcdDatatypeName (info.datatypes[3]), "uint32");
  // A binary file whose header declares 2e9 points in a few bytes.
  const std::string binary
    = "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2000000000\n"
      "HEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2000000000\nDATA binary\n"
      + std::string (24, '\0');
  // PCL's header reader alone would allocate the 24 GB: refused before it runs.
  EXPECT_FALSE (pcl::readPCDFileInfo (write (dir, "huge.pcd", binary), info, &why));
  EXPECT_NE (why.find ("memory budget"), std::string::npos) << why;
  const std::string cut = "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1000\n"
                          "HEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 1000\nDATA binary\n"
                          + std::string (24, '\0');
  EXPECT_FALSE (pcl::readPCDFileInfo (write (dir, "cut.pcd", cut), info, &why));
  EXPECT_NE (why.find ("truncated"), std::string::npos) << why;
  // A PNG named .pcd is not a PCD file (PCL's header reader takes it as an empty cloud).
  EXPECT_FALSE (pcl::readPCDFileInfo (write (dir, "image.pcd", pngDeclaring (4, 4)), info, &why));
  EXPECT_NE (why.find ("not a PCD file"), std::string::npos) << why;
}

TEST (HostileInputs, DirectoriesGivenAsFilesAreNamedAsSuch)
{
  const std::string dir = pcl_ge_test::scratchDirectory ("hostile_inputs", "directory");
  std::string why;
  std::vector<pcl::StampedPose> poses;
  EXPECT_FALSE (pcl::readTUMPoses (dir, poses, &why));
  EXPECT_NE (why.find ("is a directory"), std::string::npos) << why;
  Eigen::Isometry3f pose;
  EXPECT_FALSE (pcl::readPoseMatrixFile (dir, pose, &why));
  EXPECT_NE (why.find ("is a directory"), std::string::npos) << why;
  pcl::CameraIntrinsics k;
  EXPECT_FALSE (pcl::readIntrinsicsMatrixFile (dir, k, &why));
  EXPECT_NE (why.find ("is a directory"), std::string::npos) << why;
  pcl::PCDFileInfo info;
  EXPECT_FALSE (pcl::readPCDFileInfo (dir, info, &why));
}

TEST (HostileInputs, FrameSequenceRefusesMalformedPcdFrames)
{
  const std::string dir = pcl_ge_test::scratchDirectory ("hostile_inputs", "frames");
  // An organized 8 x 6 ASCII frame of a plane at 1 m (a pinhole camera, f = 100 px); then the
  // same with a bad token, and with float labels.
  const std::string header = "VERSION .7\nFIELDS x y z label\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\n"
                             "WIDTH 8\nHEIGHT 6\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 48\nDATA ascii\n";
  std::string rows, bad_rows;
  for (int v = 0; v < 6; ++v)
    for (int u = 0; u < 8; ++u)
    {
      const std::string x = std::to_string ((u - 3.5) / 100.0), y = std::to_string ((v - 2.5) / 100.0);
      rows += x + " " + y + " 1 1\n";
      bad_rows += x + " " + y + (u == 3 && v == 2 ? " zz 1\n" : " 1 1\n");
    }
  write (dir, "frame-000000.pcd", header + rows);
  pcl::FrameSequence sequence;
  ASSERT_TRUE (sequence.openPCDDirectory (dir)) << sequence.getLastError ();
  pcl::SensorFrame frame;
  ASSERT_TRUE (sequence.readFrame (0, frame)) << sequence.getLastError ();
  write (dir, "frame-000000.pcd", header + bad_rows);
  EXPECT_FALSE (sequence.readFrame (0, frame));
  EXPECT_NE (sequence.getLastError ().find ("'zz'"), std::string::npos) << sequence.getLastError ();
  std::string float_labels = header;
  float_labels.replace (float_labels.find ("TYPE F F F U"), 12, "TYPE F F F F");
  write (dir, "frame-000000.pcd", float_labels + rows);
  EXPECT_FALSE (sequence.readFrame (0, frame));
  EXPECT_NE (sequence.getLastError ().find ("'label'"), std::string::npos) << sequence.getLastError ();
}
