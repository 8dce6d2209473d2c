#include "core/fsutil.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.hpp"
#include "isc3_paths.hpp"

namespace isc3 {

void write_file_atomic(const std::string& path, std::string_view data) {
  const std::string tmp = path + ".tmp." + std::to_string(getpid());
  int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw Error(path + ": cannot write (" + std::strerror(errno) + ")");
  size_t off = 0;
  while (off < data.size()) {
    ssize_t n = ::write(fd, data.data() + off, data.size() - off);
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string why = std::strerror(errno);
      ::close(fd);
      ::unlink(tmp.c_str());
      throw Error(path + ": write failed (" + why + "); the earlier file is untouched");
    }
    off += static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    const std::string why = std::strerror(errno);
    ::unlink(tmp.c_str());
    throw Error(path + ": write failed (" + why + "); the earlier file is untouched");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    ::unlink(tmp.c_str());
    throw Error(path + ": cannot rename into place (" + why + ")");
  }
}

std::string read_file(const std::string& path, size_t max_bytes) {
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(st))
    throw IoError(path + ": cannot open (" + (ec ? ec.message() : std::string("no such file")) + ")");
  if (!std::filesystem::is_regular_file(st)) throw IoError(path + ": not a regular file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path + ": cannot open (" + std::strerror(errno) + ")");
  in.seekg(0, std::ios::end);
  const auto size = static_cast<size_t>(in.tellg());
  if (size > max_bytes)
    throw IoError(path + ": file too large (" + std::to_string(size) + " bytes, at most " + std::to_string(max_bytes) + ")");
  in.seekg(0);
  std::string s(size, '\0');
  in.read(s.data(), static_cast<std::streamsize>(size));
  if (!in) throw IoError(path + ": read failed");
  return s;
}

void make_dirs(const std::string& path) {
  std::error_code ec;
  std::filesystem::create_directories(path, ec);
  if (ec) throw Error(path + ": cannot create directory (" + ec.message() + ")");
}

std::string assets_dir() {
  if (const char* e = std::getenv("ISC3_ASSETS_DIR"); e && *e) return e;
  if (std::filesystem::exists(ISC3_SOURCE_ASSETS_DIR)) return ISC3_SOURCE_ASSETS_DIR;
  return ISC3_INSTALL_ASSETS_DIR;
}

std::string scripts_dir() {
  if (const char* e = std::getenv("ISC3_SCRIPTS_DIR"); e && *e) return e;
  const std::string src = std::string(ISC3_SOURCE_DIR) + "/scripts";
  if (std::filesystem::exists(src)) return src;
  return std::string(ISC3_INSTALL_ASSETS_DIR) + "/../scripts";
}

}  // namespace isc3
