/*
 * nvm.h: the simulator's non-volatile memory, a file (--nvm PATH): the block of the CANopen
 * node's stored parameters (lsvd_node_store_block, lsvd/node.h), written so that a kill at any
 * moment leaves the old file or the new one, never a mix, and read back at start.
 *
 * A write goes to PATH.tmp in the same directory, is synced (fsync), renamed over PATH (rename
 * replaces a file atomically on a POSIX file system) and the directory is synced, so that the
 * rename too is on the disk when the write returns. A PATH.tmp left by a write that was killed
 * is overwritten by the next one and never read.
 */
#ifndef SIM_NVM_H
#define SIM_NVM_H

#include <stddef.h>
#include <stdint.h>

/* Read PATH: at most cap bytes into buf, their count in *len. Returns 1 when read, 0 when there
 * is no file (nothing was stored), -1 on another error (errno set). */
int nvm_read(const char *path, uint8_t *buf, size_t cap, size_t *len);
/* Replace PATH by len bytes of data, atomically (above). Returns 0, or -1 (errno set; PATH as it
 * was). */
int nvm_write(const char *path, const uint8_t *data, size_t len);

#endif
