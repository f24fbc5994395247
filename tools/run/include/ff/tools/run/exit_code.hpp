#pragma once
// The exit codes of every freefloat command and process (freefloat, freefloat-fw, freefloat-sim,
// freefloat-singularity): scripts and the launcher of a two-process run tell a failed run from a
// command line or input file that was refused.
namespace ff::tools {

enum ExitCode : int { kExitOk = 0, kExitRunFailed = 1, kExitBadInput = 2 };

}  // namespace ff::tools
