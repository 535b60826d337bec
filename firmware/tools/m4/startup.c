/* startup.c: a bare-metal start for the MPS2 AN386 under QEMU: the vector table, a reset handler
 * that enables the FPU, copies .data, zeroes .bss, opens newlib's semihosting handles and runs
 * main(). */
#include <stdint.h>
#include <stdlib.h>

extern uint32_t __etext, __data_start, __data_end, __bss_start, __bss_end, __stack_top;
extern int main(void);
extern void initialise_monitor_handles(void);

void reset_handler(void);

static void halt(void)
{
    for (;;) {
    }
}

__attribute__((section(".vectors"), used)) static void (*const vectors[16])(void) = {
    (void (*)(void))(uintptr_t)&__stack_top,
    reset_handler,
    halt,
    halt,
    halt,
    halt,
    halt,
    0,
    0,
    0,
    0,
    halt,
    halt,
    0,
    halt,
    halt};

void reset_handler(void)
{
    uint32_t *src = &__etext;
    uint32_t *dst = &__data_start;
    /* CPACR: full access to CP10 and CP11, the FPU */
    *(volatile uint32_t *)0xE000ED88u |= 0xFu << 20;
    __asm volatile("dsb\n\tisb" ::: "memory");
    while (dst < &__data_end) {
        *dst++ = *src++;
    }
    for (dst = &__bss_start; dst < &__bss_end; ++dst) {
        *dst = 0u;
    }
    initialise_monitor_handles();
    exit(main());
}

void _init(void)
{
}
void _fini(void)
{
}
