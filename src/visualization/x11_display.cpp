#include "x11_display.h"

#include <X11/Xlib.h>
#include <chrono>
#include <cstdlib>
#include <thread>
#include <vtkRenderWindow.h>

namespace
{

/// XOpenDisplay with retries (up to ~1 s): see X11Display for why.
Display*
openDisplayWithRetry ()
{
  for (int attempt = 0; attempt < 50; ++attempt)
  {
    if (Display* display = XOpenDisplay (nullptr))
      return display;
    std::this_thread::sleep_for (std::chrono::milliseconds (20));
  }
  return nullptr;
}

std::string
displayName ()
{
  const char* name = std::getenv ("DISPLAY");
  return name ? name : "";
}

} // namespace

pcl::grasp_envelope::detail::X11Display::~X11Display ()
{
  if (display_)
    XCloseDisplay (static_cast<Display*> (display_));
}

bool
pcl::grasp_envelope::detail::X11Display::isAvailable (std::string* error)
{
  if (displayName ().empty ())
  {
    if (error)
      *error = "DISPLAY is not set (no X server; run under xvfb-run -a -s \"-screen 0 1280x1024x24\")";
    return false;
  }
  Display* connection = openDisplayWithRetry ();
  if (!connection)
  {
    if (error)
      *error = "cannot connect to the X server at DISPLAY=" + displayName ();
    return false;
  }
  XCloseDisplay (connection);
  return true;
}

bool
pcl::grasp_envelope::detail::X11Display::open (std::string* error)
{
  if (display_)
    return true;
  if (displayName ().empty ())
    return isAvailable (error);
  display_ = openDisplayWithRetry ();
  if (!display_ && error)
    *error = "cannot connect to the X server at DISPLAY=" + displayName ();
  return display_ != nullptr;
}

void
pcl::grasp_envelope::detail::X11Display::attachTo (vtkRenderWindow& window) const
{
  window.SetDisplayId (display_);
}
