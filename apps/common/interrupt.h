// Ctrl-C in the programs: SIGINT and SIGTERM set a flag that long operations poll through
// their cancel callbacks (common/cancellation.h); the program then stops at the next unit of
// work, writes nothing (outputs are written only at the end, each atomically) and exits with
// kInterruptedExitCode.
#pragma once

#include <pcl_grasp_envelope/common/cancellation.h>

namespace pcl
{
namespace grasp_envelope
{
namespace apps
{

/** \brief Exit code of a program stopped by SIGINT or SIGTERM (128 + SIGINT, as shells do). */
constexpr int kInterruptedExitCode = 130;

/** \brief Installs the SIGINT and SIGTERM handlers (once; later calls do nothing). A second
 * signal while the first is being handled ends the process at once with kInterruptedExitCode. */
void installInterruptHandlers ();

/** \brief True once SIGINT or SIGTERM arrived after installInterruptHandlers(). */
bool interrupted ();

/** \brief A cancel callback that asks to stop once interrupted(). */
CancelCallback interruptCallback ();

} // namespace apps
} // namespace grasp_envelope
} // namespace pcl
