#include <pcl_grasp_envelope/envelope/index_box.h>

#include <sstream>

bool
pcl::IndexBox::isValid (const std::array<int, 3>& dims, const std::array<bool, 3>& wrap,
                        std::string* error) const
{
  std::ostringstream reason;
  for (int a = 0; a < 3 && reason.tellp () == 0; ++a)
  {
    if (extent[a] < 1 || extent[a] > dims[a])
      reason << "extent " << extent[a] << " along axis " << a << " is outside [1, " << dims[a] << "]";
    else if (lo[a] < 0 || lo[a] >= dims[a])
      reason << "lo " << lo[a] << " along axis " << a << " is outside [0, " << dims[a] << ")";
    else if (!wrap[a] && lo[a] + extent[a] > dims[a])
      reason << "the box runs past the end of plain axis " << a << " (lo " << lo[a] << " + extent "
             << extent[a] << " > " << dims[a] << ")";
    else if (wrap[a] && extent[a] == dims[a] && lo[a] != 0)
      reason << "a whole ring along axis " << a << " must have lo 0 (got " << lo[a] << ")";
  }
  if (reason.tellp () == 0)
    return true;
  if (error)
    *error = reason.str ();
  return false;
}

std::string
pcl::IndexBox::toString () const
{
  std::ostringstream s;
  s << "lo (" << lo[0] << ", " << lo[1] << ", " << lo[2] << ") extent (" << extent[0] << ", " << extent[1]
    << ", " << extent[2] << ")";
  return s.str ();
}
