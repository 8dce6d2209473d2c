// The C ABI. Every entry point catches everything and turns it into a status + thread-local message.
#include "isc3/isc3.h"

#include <string>

#include "capi/capi_internal.hpp"
#include "isc3_paths.hpp"

namespace isc3::capi {
thread_local std::string g_last_error;
void set_error(const std::string& msg) { g_last_error = msg; }
void clear_error() { g_last_error.clear(); }
}  // namespace isc3::capi

extern "C" {

isc3_version_info isc3_version(void) {
  return isc3_version_info{ISC3_VERSION_MAJOR, ISC3_VERSION_MINOR, ISC3_VERSION_PATCH, ISC3_ABI_VERSION};
}

const char* isc3_last_error(void) { return isc3::capi::g_last_error.c_str(); }

}  // extern "C"
