#pragma once

#include <pcl_grasp_envelope/common/camera_intrinsics.h>

#include <string>

namespace pcl
{

/** \brief Reads a camera-matrix file: the 3 × 3 pinhole matrix K, row-major, three lines of three
 * numbers (`fx 0 cx`, `0 fy cy`, `0 0 1`, pixels), optionally followed by a line `width height`
 * (the image size in pixels). Blank lines and lines starting with `#` are skipped.
 *
 * This is the `frame-N.intrinsics.txt` / `camera-N.intrinsics.txt` layout of FrameSequence
 * depth directories. Without the size line the returned width and height are 0: the size is the
 * image's, which the caller fills in (FrameSequence does, per frame).
 *
 * \param[in] path the file
 * \param[out] intrinsics fx, fy, cx, cy, and the size when the file gives it (else 0 × 0);
 * unchanged on failure
 * \param[out] error receives the reason, naming the file (and line), when not null: the file is
 * missing or unreadable, a token is not a number, the matrix is not 3 × 3, its last row is not
 * (0 0 1), it has skew, a focal length is not positive, or the size line is not two positive
 * whole numbers
 * \return false on failure, logged with reportError()
 */
bool readIntrinsicsMatrixFile (const std::string& path, CameraIntrinsics& intrinsics,
                               std::string* error = nullptr);

/** \brief Writes \a intrinsics in the layout readIntrinsicsMatrixFile() reads: K, then the size
 * line when \a with_size is true.
 *
 * \param[in] path the file to create or overwrite
 * \param[in] intrinsics the intrinsics (fx, fy > 0; a positive size when \a with_size)
 * \param[in] with_size also write the line `width height`
 * \param[out] error receives the reason when not null: invalid intrinsics or a write error
 * \return false on failure, logged with reportError()
 */
bool writeIntrinsicsMatrixFile (const std::string& path, const CameraIntrinsics& intrinsics,
                                bool with_size = false, std::string* error = nullptr);

/** \brief Checks that intrinsics fit a \a width × \a height image and fills in the size when
 * \a intrinsics has none (0 × 0, as read from a file without a size line). A check: nothing is
 * logged.
 *
 * Intrinsics with a size must have exactly the image's. Without one, the principal point must
 * lie in the central half of the image (|cx − w/2| ≤ w/4, |cy − h/2| ≤ h/4): a camera matrix of
 * another resolution (twice or half the size) fails this, while real principal points lie within
 * a few per cent of the centre.
 * \param[in,out] intrinsics the intrinsics; the size is set on success when it was 0 × 0
 * \param[in] width the image width, pixels
 * \param[in] height the image height, pixels
 * \param[out] error receives what does not fit when not null
 * \return true when the intrinsics fit the image */
bool fitIntrinsicsToImage (CameraIntrinsics& intrinsics, int width, int height, std::string* error = nullptr);

} // namespace pcl
