#pragma once
// Files are written whole or not at all: write to a temporary next to the target, flush, fsync,
// then rename over the target. A crash leaves the earlier file (or none), never half a file.
#include <string>
#include <string_view>

namespace isc3 {

void write_file_atomic(const std::string& path, std::string_view data);
std::string read_file(const std::string& path, size_t max_bytes = size_t(1) << 32);
// Creates a directory and its parents; throws isc3::Error with the path on failure.
void make_dirs(const std::string& path);
// The assets directory: $ISC3_ASSETS_DIR, else the source tree's, else the installed one.
std::string assets_dir();
// The helper scripts (plots, reports): $ISC3_SCRIPTS_DIR, else the source tree's, else the installed one.
std::string scripts_dir();

}  // namespace isc3
