/* check.h: the C tests' one assertion macro; counts in test_kernel.c. */
#ifndef TESTS_CHECK_H
#define TESTS_CHECK_H

#include <stdio.h>

extern int passed;
extern int failed;

#define CHECK(cond, ...)                                                                           \
    do {                                                                                           \
        if (cond) {                                                                                \
            ++passed;                                                                              \
        } else {                                                                                   \
            ++failed;                                                                              \
            printf("FAIL %s:%d: ", __FILE__, __LINE__);                                            \
            printf(__VA_ARGS__);                                                                   \
            printf("\n");                                                                          \
        }                                                                                          \
    } while (0)

void test_node(void);  /* test_node.c */
void test_pose(void);  /* test_pose.c */
void test_jerk(void);  /* test_jerk.c */
void test_mount(void); /* test_mount.c */
void test_ik(void);    /* test_ik.c */
void test_store(void); /* test_store.c */
void test_force(void); /* test_force.c */

#endif
