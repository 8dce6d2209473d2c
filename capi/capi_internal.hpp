#pragma once
// Helpers shared by the C ABI's translation units (not installed).
#include <exception>
#include <new>
#include <string>

#include "core/error.hpp"
#include "isc3/isc3.h"

namespace isc3::capi {

void set_error(const std::string& msg);
void clear_error();

// Runs f, mapping every exception to a status and a message. Use in every extern "C" body.
template <class F>
isc3_status guard(const char* fn, F&& f) noexcept {
  try {
    clear_error();
    return f();
  } catch (const isc3::Error& e) {
    set_error(std::string(fn) + ": " + e.what());
    return ISC3_ERR_INVALID_ARGUMENT;
  } catch (const std::bad_alloc&) {
    set_error(std::string(fn) + ": out of memory");
    return ISC3_ERR_INTERNAL;
  } catch (const std::exception& e) {
    set_error(std::string(fn) + ": internal error: " + e.what());
    return ISC3_ERR_INTERNAL;
  } catch (...) {
    set_error(std::string(fn) + ": internal error (unknown exception)");
    return ISC3_ERR_INTERNAL;
  }
}

}  // namespace isc3::capi

namespace isc3::capi {
// Exception kinds that map to their own status codes (everything else: ISC3_ERR_INVALID_ARGUMENT).
struct ConfigError : isc3::Error {
  using Error::Error;
};
struct StateError : isc3::Error {
  using Error::Error;
};
struct AbiMismatch : isc3::Error {
  using Error::Error;
};
}  // namespace isc3::capi
