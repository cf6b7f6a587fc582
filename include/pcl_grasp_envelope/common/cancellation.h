#pragma once

#include <functional>
#include <string>

namespace pcl
{
namespace grasp_envelope
{

/** \brief Asked by long operations between units of work (a frame, a slice posture): return
 * true to stop. The operation then returns false with kCancelledMessage as its error and leaves
 * its output as it was. Called from the thread that runs the operation; a callback that reads
 * a flag set elsewhere (a signal handler, another thread) must read it atomically. */
using CancelCallback = std::function<bool ()>;

/** \brief The error of a cancelled operation (getLastError() then begins with it). */
constexpr const char* kCancelledMessage = "cancelled";

/** \brief True when \a callback is set and asks to stop. */
inline bool
cancelRequested (const CancelCallback& callback)
{
  return callback && callback ();
}

/** \brief True when \a error is the error of a cancelled operation. */
inline bool
isCancelledError (const std::string& error)
{
  return error.compare (0, std::char_traits<char>::length (kCancelledMessage), kCancelledMessage) == 0;
}

} // namespace grasp_envelope
} // namespace pcl
