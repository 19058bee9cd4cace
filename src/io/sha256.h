/* sha256.h — SHA-256 (FIPS 180-4) of a file, to name the commissioning products a run used
 * by their content in the store. */
#ifndef CM_SHA256_H
#define CM_SHA256_H

#include <stddef.h>

/* hex: 65 bytes. The digest of n bytes at p. */
void cm_sha256_hex(const void *p, size_t n, char *hex);

#endif
