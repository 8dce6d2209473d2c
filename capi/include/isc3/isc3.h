/* isc3: the stable C ABI (C99). Every call returns an isc3_status; on failure the message is in
 * isc3_last_error() (thread-local, valid until the next isc3 call on the same thread).
 * Nothing in this library aborts, exits or throws across this boundary. */
#ifndef ISC3_ISC3_H
#define ISC3_ISC3_H

#include <stddef.h>
#include <stdint.h>

#if defined(_WIN32)
#define ISC3_API __declspec(dllexport)
#else
#define ISC3_API __attribute__((visibility("default")))
#endif

#ifdef __cplusplus
extern "C" {
#endif

/* Bumped on every incompatible change of a struct or a call below. */
#define ISC3_ABI_VERSION 1

typedef enum isc3_status {
  ISC3_OK = 0,
  ISC3_ERR_INVALID_ARGUMENT = 1, /* null pointer, wrong size, NaN/Inf, out-of-range value */
  ISC3_ERR_STALE_HANDLE = 2,     /* destroyed or never-created handle */
  ISC3_ERR_ABI_MISMATCH = 3,     /* header and library disagree on ISC3_ABI_VERSION */
  ISC3_ERR_CONFIG = 4,           /* bad configuration (message names key, value, range) */
  ISC3_ERR_IO = 5,               /* file missing, unreadable, corrupt */
  ISC3_ERR_STATE = 6,            /* call not valid now (e.g. step before reset) */
  ISC3_ERR_INTERNAL = 7          /* a bug: please report with the message */
} isc3_status;

typedef struct isc3_version_info {
  int major, minor, patch;
  int abi; /* ISC3_ABI_VERSION of the library */
} isc3_version_info;

/* Library version and ABI version. */
ISC3_API isc3_version_info isc3_version(void);

/* The message of the last failed call on this thread ("" if none). Valid until the next isc3 call
 * on this thread. */
ISC3_API const char* isc3_last_error(void);

#ifdef __cplusplus
}
#endif

#endif /* ISC3_ISC3_H */
