#pragma once
// Runs an external program (ffmpeg, sbatch) with an argument vector: no shell, so no quoting,
// and a path holding ' or $ or spaces is passed as it is. Internal to jobs/.
#include <string>
#include <vector>

namespace hv {

// Runs argv[0] (searched in PATH) with argv and waits; stdout goes to /dev/null, and
// stderr too when quiet. Returns the exit status, 127 if it could not be started, or
// 128 + signal if it was killed.
int run_program(const std::vector<std::string>& argv, bool quiet);
// The same with stdout captured into *out (stderr passed through): sbatch --parsable.
int run_program_capture(const std::vector<std::string>& argv, std::string* out);

}  // namespace hv
