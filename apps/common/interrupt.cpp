#include "common/interrupt.h"

#include <atomic>
#include <csignal>
#include <unistd.h>

namespace
{

static_assert (std::atomic<bool>::is_always_lock_free, "a signal handler may only use lock-free atomics");
std::atomic<bool> g_interrupted{false};

extern "C" void
onSignal (int signal)
{
  if (g_interrupted.exchange (true))
    ::_exit (pcl::grasp_envelope::apps::kInterruptedExitCode); // a second Ctrl-C: stop now
  (void)signal;
}

} // namespace

void
pcl::grasp_envelope::apps::installInterruptHandlers ()
{
  static const bool installed = []
  {
    struct sigaction action = {};
    action.sa_handler = onSignal;
    sigemptyset (&action.sa_mask);
    action.sa_flags = SA_RESTART;
    sigaction (SIGINT, &action, nullptr);
    sigaction (SIGTERM, &action, nullptr);
    return true;
  }();
  (void)installed;
}

bool
pcl::grasp_envelope::apps::interrupted ()
{
  return g_interrupted.load ();
}

pcl::grasp_envelope::CancelCallback
pcl::grasp_envelope::apps::interruptCallback ()
{
  return [] { return interrupted (); };
}
