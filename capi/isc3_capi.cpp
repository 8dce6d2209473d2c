// The C ABI. Every entry point catches everything and turns it into a status + thread-local message.
#include "isc3/isc3.h"

#include <cstring>

#include "capi/capi_internal.hpp"
#include "isc3_paths.hpp"  // the project version: must equal the header's ISC3_VERSION_* (redefinition)

namespace isc3::capi {
namespace {
// Fixed storage: setting a message never allocates (and never fails).
thread_local char g_last_error[ISC3_MAX_ERROR_BYTES + 1];
}  // namespace

void set_error(const char* fn, const char* what) {
  const size_t cap = ISC3_MAX_ERROR_BYTES;
  const size_t nf = strnlen(fn, cap);
  std::memcpy(g_last_error, fn, nf);
  size_t at = nf;
  const char sep[] = ": ";
  for (size_t i = 0; sep[i] && at < cap; ++i) g_last_error[at++] = sep[i];
  const size_t nw = strnlen(what, cap + 1);
  const size_t room = cap - at;
  if (nw <= room) {
    std::memcpy(g_last_error + at, what, nw);
    at += nw;
  } else {  // cut, marked by "..."
    std::memcpy(g_last_error + at, what, room - 3);
    std::memcpy(g_last_error + cap - 3, "...", 3);
    at = cap;
  }
  g_last_error[at] = '\0';
}
void clear_error() { g_last_error[0] = '\0'; }
}  // namespace isc3::capi

extern "C" {

isc3_version_info isc3_version(void) {
  return isc3_version_info{sizeof(isc3_version_info), ISC3_VERSION_MAJOR, ISC3_VERSION_MINOR, ISC3_VERSION_PATCH,
                           ISC3_ABI_VERSION};
}

const char* isc3_last_error(void) { return isc3::capi::g_last_error; }

}  // extern "C"
