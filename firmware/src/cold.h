/* cold.h: LSVD_COLD marks a function that runs once, at initialisation (a robot's constants, a
 * controller's bounds, the presets): GCC and Clang optimise it for size rather than speed and
 * place it apart from the control cycle's code; other compilers ignore it. Internal. */
#ifndef LSVD_COLD_H
#define LSVD_COLD_H

#if defined(__GNUC__)
#define LSVD_COLD __attribute__((cold))
#else
#define LSVD_COLD
#endif

#endif /* LSVD_COLD_H */
