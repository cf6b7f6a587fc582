#include <pcl_grasp_envelope/common/error.h>
#include <pcl_grasp_envelope/common/memory_budget.h>

#include <cmath>
#include <cstdlib>
#include <sstream>

std::size_t
pcl::grasp_envelope::defaultMemoryBudgetBytes ()
{
  constexpr double kDefaultMiB = 4096.0;
  double mib = kDefaultMiB;
  if (const char* env = std::getenv ("PCL_GE_MEMORY_BUDGET_MB"))
  {
    char* end = nullptr;
    const double v = std::strtod (env, &end);
    if (end != env && *end == '\0' && std::isfinite (v) && v > 0.0 && v < 1e12)
      mib = v;
  }
  return static_cast<std::size_t> (mib * 1024.0 * 1024.0);
}

bool
pcl::grasp_envelope::checkMemoryEstimate (double bytes, std::size_t budget_bytes, const std::string& what,
                                          const std::string& how_to_raise, std::string* error)
{
  if (budget_bytes == 0)
    budget_bytes = defaultMemoryBudgetBytes ();
  if (std::isfinite (bytes) && bytes <= static_cast<double> (budget_bytes))
    return true;
  std::ostringstream s;
  s.precision (4);
  s << what << " needs about ";
  if (std::isfinite (bytes))
    s << bytes / (1024.0 * 1024.0) << " MiB";
  else
    s << "more memory than can be counted";
  s << ", over the memory budget of " << static_cast<double> (budget_bytes) / (1024.0 * 1024.0)
    << " MiB; nothing was allocated (raise the budget with "
    << (how_to_raise.empty () ? std::string () : how_to_raise + " or ")
    << "the environment variable PCL_GE_MEMORY_BUDGET_MB if this is intended)";
  return reportError ("pcl::grasp_envelope::checkMemoryEstimate", s.str (), error);
}
