/**
 * @file run_key.h
 * @brief Take the per-run key from the file descriptor arm_sil handed down
 *        (docs/security.md): the one reader, used by arm_firmware and by
 *        the host programs (armsim/sil_auth.hpp).
 *
 * arm_sil writes the MSG_AUTH_KEY_BYTES key into a pipe, lets the child
 * inherit the read end, and puts its number in MSG_AUTH_KEY_FD_ENV.  The
 * child reads the key once, closes the descriptor and removes the variable,
 * so the key is never on a command line, in the environment or in a file.
 * POSIX (host only).
 */
#ifndef ARMFW_HAL_RUN_KEY_H
#define ARMFW_HAL_RUN_KEY_H

#include <stdint.h>

#include "armfw/msg_auth.h"

#ifdef __cplusplus
extern "C" {
#endif

/**
 * Read the key from the descriptor named by MSG_AUTH_KEY_FD_ENV, then close
 * it and unset the variable.
 * @param why on failure, a reason ("ARMSIL_KEY_FD is not set (...)", ...)
 *            of at most 127 characters; may be NULL
 * @retval 0  @p key holds the key
 * @retval -1 no variable, not a descriptor number, or not exactly
 *            MSG_AUTH_KEY_BYTES bytes before end of file (nothing usable in @p key)
 */
int run_key_take(uint8_t key[MSG_AUTH_KEY_BYTES], char why[128]);

#ifdef __cplusplus
}
#endif

#endif /* ARMFW_HAL_RUN_KEY_H */
