/* fuzz_socketcand_client.c: libFuzzer harness for the simulator's socketcand client: a server's
 * bytes parsed at every stage of the handshake, the frames it takes going to a real bus queue. */
#include <stddef.h>
#include <stdint.h>

#include "bus.h"

int socketcand_client_fuzz_input(const uint8_t *data, size_t size, sim_bus *bus);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static sim_bus bus;
    struct can_frame f;
    bus_init(&bus);
    socketcand_client_fuzz_input(data, size, &bus);
    while (bus_next(&bus, &f)) {
        if (f.can_dlc > 8 || ((f.can_id & CAN_EFF_FLAG) == 0 && f.can_id > CAN_SFF_MASK)) {
            __builtin_trap();
        }
    }
    return 0;
}
