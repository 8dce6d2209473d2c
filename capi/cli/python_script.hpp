#pragma once
// The CLI's plots come from Python scripts in scripts/ (found by scripts_dir(): the source tree, the
// install, or $ISC3_SCRIPTS_DIR), run with Debian's /usr/bin/python3 and its numpy and matplotlib.
#include <string>
#include <vector>

namespace isc3::cli {

inline constexpr const char* kPython = "/usr/bin/python3";

struct ScriptRun {
  int status = -1;     // the script's exit status (0 ok); -1: it could not be started
  std::string output;  // what it printed (stdout and stderr), at most its last 4000 characters
};

// Runs scripts/<name> with the arguments (each quoted for the shell). Throws isc3::Error when the
// script or the interpreter is missing, naming which.
ScriptRun run_python_script(const std::string& name, const std::vector<std::string>& args);

}  // namespace isc3::cli
