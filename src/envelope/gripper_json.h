#pragma once

#include <pcl_grasp_envelope/envelope/gripper_model.h>

#include <string>

namespace pcl
{
namespace grasp_envelope
{
namespace detail
{

// Parses a gripper JSON object (GripperModel::toJson()) into \a gripper without logging, for
// the readers that embed one (collision-map headers, envelope JSON) and report the failure
// once themselves. False with the reason in \a message; \a gripper unchanged then.
bool parseGripperJson (const std::string& text, GripperModel& gripper, std::string& message);

} // namespace detail
} // namespace grasp_envelope
} // namespace pcl
