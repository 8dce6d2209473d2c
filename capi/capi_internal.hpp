#pragma once
// Helpers shared by the C ABI's translation units (not installed).
#include <exception>
#include <new>
#include <string>

#include "core/error.hpp"
#include "isc3/isc3.h"

namespace isc3::capi {

// Exception kinds that map to their own status codes (isc3::Error: ISC3_ERR_INVALID_ARGUMENT,
// isc3::IoError: ISC3_ERR_IO).
struct ConfigError : isc3::Error {
  using Error::Error;
};
struct StateError : isc3::Error {
  using Error::Error;
};
struct AbiMismatch : isc3::Error {
  using Error::Error;
};
struct StaleHandle : isc3::Error {
  using Error::Error;
};

// "fn: what", cut to ISC3_MAX_ERROR_BYTES.
void set_error(const char* fn, const char* what);
void clear_error();

// Runs f, mapping every exception to a status and a message naming fn (the call the user made).
// Use in every extern "C" body.
template <class F>
isc3_status guard(const char* fn, F&& f) noexcept {
  try {
    clear_error();
    try {
      return f();
    } catch (const StaleHandle& e) {
      set_error(fn, e.what());
      return ISC3_ERR_STALE_HANDLE;
    } catch (const ConfigError& e) {
      set_error(fn, e.what());
      return ISC3_ERR_CONFIG;
    } catch (const StateError& e) {
      set_error(fn, e.what());
      return ISC3_ERR_STATE;
    } catch (const AbiMismatch& e) {
      set_error(fn, e.what());
      return ISC3_ERR_ABI_MISMATCH;
    } catch (const isc3::IoError& e) {
      set_error(fn, e.what());
      return ISC3_ERR_IO;
    } catch (const isc3::Error& e) {
      set_error(fn, e.what());
      return ISC3_ERR_INVALID_ARGUMENT;
    } catch (const std::bad_alloc&) {
      set_error(fn, "out of memory");
      return ISC3_ERR_INTERNAL;
    } catch (const std::exception& e) {
      set_error(fn, (std::string("internal error: ") + e.what()).c_str());
      return ISC3_ERR_INTERNAL;
    }
  } catch (...) {  // also a bad_alloc while building a message above
    set_error(fn, "internal error (unknown exception)");
    return ISC3_ERR_INTERNAL;
  }
}

}  // namespace isc3::capi
