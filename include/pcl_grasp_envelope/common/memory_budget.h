#pragma once

#include <cstddef>
#include <string>

namespace pcl
{
namespace grasp_envelope
{

/** \brief The memory budget that sizes estimated before an allocation are checked against,
 * unless a caller gives its own: the environment variable PCL_GE_MEMORY_BUDGET_MB (MiB, a
 * positive number) when set, else 4096 MiB. */
std::size_t defaultMemoryBudgetBytes ();

/** \brief Checks an estimated allocation against a budget before it is made.
 * \param[in] bytes the estimated size (may exceed any size_t: a double)
 * \param[in] budget_bytes the budget; 0 means defaultMemoryBudgetBytes()
 * \param[in] what what needs the memory ("the 60000 x 60000 depth image of a.png")
 * \param[in] how_to_raise how the user raises the budget ("--memory-budget-mb"); the environment
 * variable PCL_GE_MEMORY_BUDGET_MB is always named as well
 * \param[out] error the reason on failure, naming the estimate, the budget and how to raise it
 * \return false when \a bytes is not finite or exceeds the budget */
bool checkMemoryEstimate (double bytes, std::size_t budget_bytes, const std::string& what,
                          const std::string& how_to_raise, std::string* error = nullptr);

} // namespace grasp_envelope
} // namespace pcl
