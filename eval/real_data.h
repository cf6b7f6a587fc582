#pragma once
// The evaluation on real data: every labelled object of the mOSD tabletop scenes.

#include <string>

namespace pcl_ge_eval
{

/** \brief Runs the envelope extraction on every labelled object of every mOSD scene under
 * \a data_dir (mosd_tabletop/*.pcd; label / 10 = object id, 1 the table) at \a resolution and
 * writes one CSV row per object to \a csv_path: the primitive fitted to its labelled points,
 * times, Q, the listed postures checked by the test oracle against ALL observed points
 * (precision) and whether their closing fingers meet the object first (contact), and the
 * segmentation figures of the scene (objects matched by UnlabelledInstanceSegmentation at
 * IoU ≥ 0.5).
 * \return false when the scenes cannot be read or the CSV cannot be written (the message is
 * printed). */
bool evaluateMosd (const std::string& data_dir, float resolution, const std::string& cache_dir,
                   const std::string& csv_path);

} // namespace pcl_ge_eval
