#pragma once

#include <string>

namespace pcl
{
namespace grasp_envelope
{

/** \brief The library's one way of reporting a failure (docs/architecture.md, "Errors").
 *
 * Logs `[where] message` with PCL_ERROR, stores \a message in \a error when it is given, and
 * returns false, so that a fallible function can end with `return reportError (...)`.
 * Classes keep the message for getLastError(); free functions hand it back through their last
 * parameter `std::string* error`.
 *
 * \param[in] where the reporting function, PCL style: "pcl::Class::method"
 * \param[in] message what is wrong, in words a user can act on (no trailing newline)
 * \param[out] error receives \a message when not null
 */
bool reportError (const char* where, const std::string& message, std::string* error = nullptr);

} // namespace grasp_envelope
} // namespace pcl
