#include "capi/cli/python_script.hpp"

#include <cstdio>
#include <filesystem>

#include "core/error.hpp"
#include "core/fsutil.hpp"

namespace isc3::cli {

namespace {
std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}
}  // namespace

ScriptRun run_python_script(const std::string& name, const std::vector<std::string>& args) {
  const std::string script = scripts_dir() + "/" + name;
  if (!std::filesystem::is_regular_file(script)) throw Error(script + " not found (set ISC3_SCRIPTS_DIR)");
  if (!std::filesystem::exists(kPython))
    throw Error(std::string(kPython) + " not found (needs Python 3 with numpy and matplotlib: scripts/install-deps.sh)");
  std::string cmd = kPython;
  cmd += ' ';
  cmd += shell_quote(script);
  for (const auto& a : args) {
    cmd += ' ';
    cmd += shell_quote(a);
  }
  cmd += " 2>&1";
  std::fflush(stdout);
  ScriptRun run;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return run;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) {
    run.output.append(buf, n);
    if (run.output.size() > 8000) run.output.erase(0, run.output.size() - 4000);
  }
  const int rc = pclose(p);
  run.status = rc == -1 ? -1 : WEXITSTATUS(rc);
  if (run.output.size() > 4000) run.output.erase(0, run.output.size() - 4000);
  return run;
}

}  // namespace isc3::cli
