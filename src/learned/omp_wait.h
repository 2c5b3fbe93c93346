// libgomp's wait policy for the learned front-ends' LibTorch threads. libgomp reads
// OMP_WAIT_POLICY once, when it is loaded, and every dkvins executable loads it at start (OpenBLAS
// and CHOLMOD need it), long before the LibTorch plugin: a setenv() at plugin load is too late.
// Its default lets an idle thread spin up to 300k iterations before it sleeps; at
// learned.threads 2 on a loaded 2-core machine that spinning took 443 s of CPU over a 2903 s run
// where PASSIVE took 35 s over 332 s (docs/learned_frontends.md). So the policy is set in the
// environment and the program restarted, before it does anything else.
#pragma once

namespace dkvins::learned {

// When OMP_WAIT_POLICY is not set: sets it to PASSIVE and re-executes the running program
// (/proc/self/exe) with argv, which then finds it set; does not return then. Returns at once
// when the user has set it (any value is kept), under valgrind (whose /proc/self/exe is its own
// tool: scripts/callgrind_vio.sh sets the variable), and when the re-exec fails (the program then
// runs with libgomp's default policy).
void RestartWithPassiveOmpWait(char** argv);

}  // namespace dkvins::learned
