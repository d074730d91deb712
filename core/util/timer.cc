#include "core/util/timer.h"

#include <sys/resource.h>

namespace hair4d {

long PeakResidentBytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss * 1024L;  // Linux reports kilobytes.
}

}  // namespace hair4d
