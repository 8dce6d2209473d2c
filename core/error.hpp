#pragma once
// The one exception type of isc3. Messages say what went wrong and where (file:line, field, range).
// Exceptions never cross the C ABI: capi/ turns them into status codes and isc3_last_error().
#include <stdexcept>
#include <string>

namespace isc3 {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

// A file that is missing, unreadable, not a regular file, too large or corrupt (the C ABI's
// ISC3_ERR_IO). The message names the file.
class IoError : public Error {
 public:
  using Error::Error;
};

}  // namespace isc3
