#pragma once

#include <string>

class vtkRenderWindow;

namespace pcl
{
namespace grasp_envelope
{
namespace detail
{

/** \brief The viewer's connection to the X server: the only place that talks to Xlib.
 *
 * Opened by the viewer itself, with retries, and handed to VTK's render window, because Xvfb
 * on some virtual machines drops a few percent of new connections during the connection
 * setup and VTK aborts the process when its own XOpenDisplay fails. The connection stays open
 * while render windows come and go (Xvfb without -noreset resets when its last client leaves,
 * failing the next window); it is closed when this object goes, after the windows using it. */
class X11Display
{
public:
  X11Display () = default;
  ~X11Display ();

  X11Display (const X11Display&) = delete;
  X11Display& operator= (const X11Display&) = delete;

  /** \brief True when an X server can be reached: DISPLAY is set and a connection opens (it
   * is closed again); otherwise false with the reason in \a error. A check: nothing is
   * logged. */
  static bool isAvailable (std::string* error = nullptr);

  /** \brief Opens the connection (with retries) unless it is open; false with the reason in
   * \a error. Not logged: the caller reports. */
  bool open (std::string* error = nullptr);

  /** \brief True when open() has succeeded. */
  bool isOpen () const { return display_ != nullptr; }

  /** \brief Makes \a window use this connection (call before the window asks for its screen
   * size, or VTK opens a connection of its own). */
  void attachTo (vtkRenderWindow& window) const;

private:
  void* display_ = nullptr; // Display*
};

} // namespace detail
} // namespace grasp_envelope
} // namespace pcl
