/* cold.h: where functions go. LSVD_COLD marks a function that runs once, at initialisation (a
 * robot's constants, a controller's bounds, the presets): GCC and Clang optimise it for size
 * rather than speed and place it apart from the control cycle's code; other compilers ignore
 * it. LSVD_OWN_FRAME (below) keeps a function's frame its own, LSVD_INLINE takes one into its
 * caller. Internal. */
#ifndef LSVD_COLD_H
#define LSVD_COLD_H

#if defined(__GNUC__)
#define LSVD_COLD __attribute__((cold))
#else
#define LSVD_COLD
#endif

/* LSVD_OWN_FRAME keeps a function out of line (GCC and Clang would inline a static function
 * called once), so that its locals are on the stack only while it runs, not in its caller's
 * frame for every call; other compilers ignore it. */
#if defined(__GNUC__)
#define LSVD_OWN_FRAME __attribute__((noinline))
#else
#define LSVD_OWN_FRAME
#endif

/* LSVD_INLINE takes a part of a function, written as a function of its own for the reader, into
 * its caller before the caller is optimised, so that it compiles as if written there (GCC and
 * Clang; a plain inline elsewhere). */
#if defined(__GNUC__)
#define LSVD_INLINE __attribute__((always_inline)) inline
#else
#define LSVD_INLINE inline
#endif

#endif /* LSVD_COLD_H */
