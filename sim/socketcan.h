/*
 * socketcan.h: the SocketCAN transport: a raw AF_CAN socket bound to an interface (vcan0, can0).
 * Fails with a clear message where the kernel has no SocketCAN (errno 97, EAFNOSUPPORT).
 */
#ifndef SIM_SOCKETCAN_H
#define SIM_SOCKETCAN_H

#include "bus.h"

/* Returns 0 and fills *t, or -1 with errno set and a message in err. */
int socketcan_open(bus_transport *t, const char *ifname, char *err, size_t err_len);

#endif
