#pragma once
// The evaluation on real data: every labelled object of the mOSD tabletop scenes, and the
// pipeline on the real sequences (7-Scenes, PCL's grabber sequence, the arc2017 bin).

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

/** \brief Runs GraspEnvelopePipeline on each real sequence found under \a data_dir: 7-Scenes
 * RedKitchen (5 frames fused, the mug on the table), PCL's grabber sequence (3 frames without
 * poses, tracked) and the arc2017 two-camera bin (views aligned, empty-bin background, the
 * flashlight at 3 mm). Writes one CSV row per run to \a csv_path: the target's primitive, Q,
 * the stage times, the estimation's reason and diagnosis when it gives fewer envelopes than
 * asked (or the failed step), and every listed posture checked by the test oracle against the
 * measured points of every frame of the sequence (7-Scenes: all kept frames, every second
 * pixel) within 0.4 m of the target — precision — and for contact with the points within one
 * cell of the target's fused surface.
 * \return false when no sequence is found or the CSV cannot be written (the message is
 * printed). */
bool evaluateSequences (const std::string& data_dir, const std::string& cache_dir,
                        const std::string& csv_path);

} // namespace pcl_ge_eval
