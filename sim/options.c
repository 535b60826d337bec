/* options.c: see options.h. */
#include "options.h"

#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define MAX_OPTIONS 96

void options_usage(FILE *out, const sim_option *opts, int n, const char *const *texts)
{
    int i;
    for (i = 0; i < n; ++i) {
        char head[64];
        char help[640];
        const char *p = help;
        int width;
        snprintf(help, sizeof help, opts[i].help, texts[opts[i].shows[0]], texts[opts[i].shows[1]]);
        if (opts[i].section != NULL) {
            fprintf(out, "%s:\n", opts[i].section);
        }
        width = snprintf(head, sizeof head, "  --%s%s%s", opts[i].name, opts[i].arg ? " " : "",
                         opts[i].arg ? opts[i].arg : "");
        fputs(head, out);
        if (width >= 27) {
            fprintf(out, "\n%27s", "");
        } else {
            fprintf(out, "%*s", 27 - width, "");
        }
        /* continuation lines indented under the help column */
        while (*p != '\0') {
            const char *nl = strchr(p, '\n');
            const size_t len = nl != NULL ? (size_t)(nl - p) : strlen(p);
            fprintf(out, "%.*s\n", (int)len, p);
            if (nl == NULL) {
                break;
            }
            p = nl + 1;
            fprintf(out, "%27s", "");
        }
    }
}

static int fail(const char *prog, const char *name, const char *value, const char *why)
{
    fprintf(stderr, "%s: --%s %s: %s\n(try %s --help)\n", prog, name, value, why, prog);
    return -1;
}

static int parse_value(const char *prog, const sim_option *o, void *value, const char *arg)
{
    char why[160];
    char *end = NULL;
    double v;
    if (o->kind == OPT_STRING) {
        *(const char **)value = arg;
        return 0;
    }
    if (o->kind == OPT_LIST) {
        const char **list = (const char **)value;
        int k = 0;
        while (k < (int)o->max && list[k] != NULL) {
            ++k;
        }
        if (k == (int)o->max) {
            snprintf(why, sizeof why, "given more than %g times", o->max);
            return fail(prog, o->name, arg, why);
        }
        list[k] = arg;
        list[k + 1] = NULL;
        return 0;
    }
    errno = 0;
    v = strtod(arg, &end);
    if (end == arg || *end != '\0' || errno != 0 || !isfinite(v)) {
        return fail(prog, o->name, arg, "not a finite number");
    }
    if (o->kind == OPT_COUNT && v != floor(v)) {
        return fail(prog, o->name, arg, "not a whole number");
    }
    if ((o->min_open ? !(v > o->min) : !(v >= o->min)) || !(v <= o->max)) {
        snprintf(why, sizeof why, "must be in %s%g, %g]", o->min_open ? "(" : "[", o->min, o->max);
        return fail(prog, o->name, arg, why);
    }
    if (o->kind == OPT_COUNT) {
        *(long long *)value = (long long)v;
    } else {
        *(double *)value = v;
    }
    return 0;
}

int options_parse(const char *prog, const sim_option *opts, int n, void *base, int argc,
                  char **argv)
{
    struct option table[MAX_OPTIONS + 2];
    int i;
    int opt;
    int index = 0;
    if (n > MAX_OPTIONS) {
        fprintf(stderr, "%s: too many options for the parser\n", prog);
        return -1;
    }
    for (i = 0; i < n; ++i) {
        table[i].name = opts[i].name;
        table[i].has_arg = opts[i].kind == OPT_FLAG ? no_argument : required_argument;
        table[i].flag = NULL;
        table[i].val = 256 + i;
    }
    table[n].name = "help";
    table[n].has_arg = no_argument;
    table[n].flag = NULL;
    table[n].val = 'h';
    memset(&table[n + 1], 0, sizeof table[n + 1]);
    opterr = 0;
    while ((opt = getopt_long(argc, argv, ":h", table, &index)) != -1) {
        if (opt == 'h') {
            return 1;
        }
        if (opt == '?' || opt == ':') {
            const char *what = argv[optind - 1];
            fprintf(stderr, "%s: %s '%s'\n(try %s --help)\n", prog,
                    opt == ':' ? "a value is missing after" : "unknown option", what, prog);
            return -1;
        }
        {
            const sim_option *o = &opts[opt - 256];
            void *value = (char *)base + o->offset;
            if (o->kind == OPT_FLAG) {
                *(int *)value = 1;
            } else if (parse_value(prog, o, value, optarg) != 0) {
                return -1;
            }
        }
    }
    if (optind < argc) {
        fprintf(stderr, "%s: unexpected argument '%s'\n(try %s --help)\n", prog, argv[optind],
                prog);
        return -1;
    }
    return 0;
}

int options_numbers(const char *text, double *out, int n, double lo, double hi, int lo_open)
{
    const char *p = text;
    int i;
    for (i = 0; i < n; ++i) {
        char *end = NULL;
        errno = 0;
        out[i] = strtod(p, &end);
        if (end == p || errno != 0 || !isfinite(out[i]) || (i < n - 1 && *end != ',') ||
            (i == n - 1 && *end != '\0') || (lo_open ? !(out[i] > lo) : !(out[i] >= lo)) ||
            !(out[i] <= hi)) {
            return -1;
        }
        p = end + 1;
    }
    return 0;
}
