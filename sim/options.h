/*
 * options.h: a command line described once, by a table: the usage text, the getopt_long table
 * and the range checks all come from it.
 *
 * Each option has a kind: a flag (int set to 1), a string, a list (a string that may be given up
 * to `max` times, into a NULL-terminated array of max + 1), a number (a finite double within
 * [min, max], or (min, max] with min_open) or a count (an integer within [min, max]). Values are
 * parsed strictly: "12abc", "nan", "1e400" and out-of-range values are refused with a message
 * that names the option, the value and the range. Each value goes to its offset in the struct
 * options_parse() is given.
 */
#ifndef SIM_OPTIONS_H
#define SIM_OPTIONS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>

typedef enum { OPT_FLAG, OPT_STRING, OPT_LIST, OPT_NUMBER, OPT_COUNT } opt_kind;

typedef struct {
    const char *section; /* a heading printed before this option, or NULL */
    const char *name;    /* the long name, without "--" */
    const char *arg;     /* the value's name in the usage text (NULL for a flag) */
    opt_kind kind;
    size_t offset;          /* of its value in the struct: int (flag), const char * (string),
                               const char *[max + 1] (list), double (number), long long (count) */
    double min, max;        /* range of a number or count */
    bool min_open;          /* a number must be > min */
    unsigned char shows[2]; /* the texts of its help's %s: indices into options_usage's texts */
    const char *help;       /* a printf format ("%%" for a '%'); '\n' continues on the next line */
} sim_option;

/* Print the options' part of the usage text, with texts[opts[i].shows[k]] for the k-th %s of
 * opts[i].help (the stated defaults). */
void options_usage(FILE *out, const sim_option *opts, int n, const char *const *texts);

/* Parse argv into the struct at base. Returns 0, 1 when --help was given (the caller prints the
 * usage), or -1 after printing "PROG: what was wrong" on stderr. */
int options_parse(const char *prog, const sim_option *opts, int n, void *base, int argc,
                  char **argv);

/* n comma-separated finite numbers of text into out, each within [lo, hi] (lo itself refused
 * when lo_open; -HUGE_VAL, HUGE_VAL for any): 0, or -1 (out then partly written). */
int options_numbers(const char *text, double *out, int n, double lo, double hi, int lo_open);

#endif
