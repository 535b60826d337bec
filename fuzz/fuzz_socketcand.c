/* fuzz_socketcand.c: libFuzzer harness for the socketcand server's line parser, at every handshake
 * stage (hi, open, raw mode), with the frames it accepts going to a real bus queue. */
#include <stddef.h>
#include <stdint.h>

#include "bus.h"

int socketcand_fuzz_input(const uint8_t *data, size_t size, sim_bus *bus);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static sim_bus bus;
    struct can_frame f;
    bus_init(&bus);
    socketcand_fuzz_input(data, size, &bus);
    while (bus_next(&bus, &f)) {
        if (f.can_dlc > 8) {
            __builtin_trap();
        }
    }
    return 0;
}
