#pragma once

#include <pcl_grasp_envelope/visualization/viewer_geometry.h>

#include <functional>
#include <memory>
#include <string>

namespace pcl
{
namespace grasp_envelope
{
namespace detail
{

class X11Display;

/** \brief The viewer's VTK side and nothing else: turns viewer_geometry layers, the caption and
 * the camera into a PCLVisualizer's actors, renders them on screen or off screen, writes
 * screenshots and forwards key presses. What is drawn is decided elsewhere
 * (GraspEnvelopeVisualizer with viewer_geometry). Its header names no VTK type, so the
 * façade's source includes no VTK header. */
class VtkEnvelopeView
{
public:
  /** \brief Called with the X key symbol of every key pressed in the window. */
  using KeyCallback = std::function<void (const std::string& key_sym)>;

  VtkEnvelopeView ();
  ~VtkEnvelopeView ();

  VtkEnvelopeView (const VtkEnvelopeView&) = delete;
  VtkEnvelopeView& operator= (const VtkEnvelopeView&) = delete;

  /** \brief Creates the render window on \a display (opened by the caller), off screen or as
   * an interactive window of \a width × \a height pixels, white background; \a on_key gets the
   * window's key presses (interactive only). */
  void open (const std::shared_ptr<X11Display>& display, bool offscreen, int width, int height,
             const KeyCallback& on_key);

  /** \brief True after open(). */
  bool isOpen () const;

  /** \brief True when open() made an off-screen window. */
  bool isOffscreen () const;

  /** \brief Shows \a layer, replacing the layer of the same name; an empty layer removes it. */
  void setLayer (const viewer_geometry::Layer& layer);

  /** \brief Removes the layer named \a name, if shown. */
  void removeLayer (const std::string& name);

  /** \brief The caption in the top left corner. */
  void setCaption (const std::string& text);

  /** \brief Places the camera (see viewer_geometry::CameraView). */
  void setCamera (const viewer_geometry::CameraView& camera);

  /** \brief Resizes the window / image, pixels. */
  void setSize (int width, int height);

  /** \brief Renders the current state. */
  void render ();

  /** \brief Renders and writes the image as a PNG to \a path; false when the file was not
   * written. */
  bool writePng (const std::string& path);

  /** \brief Runs the interactive window until it is closed. */
  void spin ();

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

} // namespace detail
} // namespace grasp_envelope
} // namespace pcl
