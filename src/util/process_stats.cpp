#include "util/process_stats.h"

#include <fstream>
#include <string>

namespace facecap {

long ResidentSetKb() {
  std::ifstream status("/proc/self/status");
  std::string key;
  while (status >> key) {
    if (key == "VmRSS:") {
      long kb = 0;
      status >> kb;
      return kb;
    }
    status.ignore(1 << 12, '\n');
  }
  return 0;
}

}  // namespace facecap
