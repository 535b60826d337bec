/* socketcan.c: see socketcan.h. */
#define _DEFAULT_SOURCE
#include "socketcan.h"

#include <errno.h>
#include <fcntl.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

typedef struct {
    int fd;
} socketcan_state;

static void sc_poll(bus_transport *t, sim_bus *bus, int timeout_ms)
{
    socketcan_state *s = (socketcan_state *)t->state;
    struct pollfd p = {s->fd, POLLIN, 0};
    struct canfd_frame fd;
    int n;
    if (poll(&p, 1, timeout_ms) <= 0) {
        return;
    }
    /* at most BUS_POLL_FRAMES per poll: the rest waits in the socket's queue. Extended, remote,
     * error and CAN FD frames go on to the node, which counts and refuses them. */
    for (n = 0; n < BUS_POLL_FRAMES; ++n) {
        struct can_frame f;
        const ssize_t got = read(s->fd, &fd, sizeof fd);
        if (got != (ssize_t)CAN_MTU && got != (ssize_t)CANFD_MTU) {
            break;
        }
        memset(&f, 0, sizeof f);
        f.can_id = fd.can_id;
        f.can_dlc = fd.len > CAN_MAX_DLEN ? CAN_MAX_DLEN : fd.len;
        memcpy(f.data, fd.data, f.can_dlc);
        if (got == (ssize_t)CANFD_MTU) {
            f.__res0 = BUS_FRAME_FD;
        }
        bus_receive(bus, &f);
    }
}

static void sc_send(bus_transport *t, const struct can_frame *frame)
{
    socketcan_state *s = (socketcan_state *)t->state;
    (void)!write(s->fd, frame, sizeof *frame); /* a full device queue drops, like a busy bus */
}

static void sc_close(bus_transport *t)
{
    socketcan_state *s = (socketcan_state *)t->state;
    if (s != NULL) {
        close(s->fd);
        free(s);
        t->state = NULL;
    }
}

int socketcan_open(bus_transport *t, const char *ifname, char *err, size_t err_len)
{
    struct sockaddr_can addr;
    struct ifreq ifr;
    socketcan_state *s;
    const int fd = socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (fd < 0) {
        snprintf(err, err_len,
                 "SocketCAN is not available (socket(AF_CAN) failed: %s, errno %d); this kernel "
                 "has no SocketCAN: use --can socketcand:127.0.0.1:PORT instead",
                 strerror(errno), errno);
        return -1;
    }
    memset(&ifr, 0, sizeof ifr);
    snprintf(ifr.ifr_name, sizeof ifr.ifr_name, "%s", ifname);
    if (ioctl(fd, SIOCGIFINDEX, &ifr) < 0) {
        snprintf(err, err_len,
                 "no CAN interface '%s' (%s); create one with: modprobe vcan; ip link add dev "
                 "%s type vcan; ip link set up %s",
                 ifname, strerror(errno), ifname, ifname);
        close(fd);
        return -1;
    }
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifr.ifr_ifindex;
    if (bind(fd, (struct sockaddr *)&addr, sizeof addr) < 0) {
        snprintf(err, err_len, "cannot bind to '%s': %s", ifname, strerror(errno));
        close(fd);
        return -1;
    }
    {
        /* see what others put on the bus, to count it: CAN FD frames (on an interface whose MTU
         * allows them) and error frames */
        const int one = 1;
        const can_err_mask_t errors = CAN_ERR_MASK;
        (void)setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &one, sizeof one);
        (void)setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &errors, sizeof errors);
    }
    fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK);
    s = (socketcan_state *)malloc(sizeof *s);
    if (s == NULL) {
        close(fd);
        snprintf(err, err_len, "out of memory");
        return -1;
    }
    s->fd = fd;
    t->name = "socketcan";
    t->state = s;
    t->poll = sc_poll;
    t->send = sc_send;
    t->answer = NULL; /* no peer identity: an answer goes to every peer */
    t->close = sc_close;
    return 0;
}
