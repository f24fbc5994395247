#pragma once
// The exit codes of every freefloat command and process (freefloat, freefloat-fw, freefloat-sim,
// freefloat-singularity): scripts and the launcher of a two-process run tell a failed run from a
// command line or input file that was refused, and both from a run that went to the end but whose
// fault protection stopped the arm although the scenario injected no fault.
namespace ff::tools {

enum ExitCode : int { kExitOk = 0, kExitRunFailed = 1, kExitBadInput = 2, kExitEndedInProtection = 3 };

}  // namespace ff::tools
