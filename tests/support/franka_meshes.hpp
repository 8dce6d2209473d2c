#pragma once
// Where the official Franka meshes are: they are never part of the repository, a user points the project
// at a directory laid out like franka_description's (visual/*.dae). Searched in order: $ISC3_FRANKA_MESHES,
// then shared/assets/franka-meshes beside the source tree or beside any of its parent directories.
#include <cstdlib>
#include <filesystem>
#include <string>

namespace isc3::test_support {

inline bool holds_franka_meshes(const std::filesystem::path& dir) {
  std::error_code ec;
  return std::filesystem::is_regular_file(dir / "visual" / "link0.dae", ec);
}

// The directory found, or empty (callers skip what needs the meshes and say where they looked).
inline std::string franka_meshes_dir(const std::string& source_dir) {
  if (const char* env = std::getenv("ISC3_FRANKA_MESHES"); env && *env) return holds_franka_meshes(env) ? env : "";
  std::error_code ec;
  for (std::filesystem::path dir = std::filesystem::weakly_canonical(source_dir, ec); !dir.empty(); dir = dir.parent_path()) {
    const std::filesystem::path candidate = dir / "shared" / "assets" / "franka-meshes";
    if (holds_franka_meshes(candidate)) return candidate.string();
    if (dir == dir.parent_path()) break;
  }
  return "";
}

inline const char* franka_meshes_search_path() {
  return "$ISC3_FRANKA_MESHES, or shared/assets/franka-meshes beside the source tree or a parent of it";
}

}  // namespace isc3::test_support
