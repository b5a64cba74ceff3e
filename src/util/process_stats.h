// What the process costs the machine, for the soak and --measure reports.
#pragma once

namespace facecap {

// The resident set size of this process (VmRSS of /proc/self/status) in KiB; 0 where it cannot
// be read (not Linux).
long ResidentSetKb();

}  // namespace facecap
