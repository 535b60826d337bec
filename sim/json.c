/* json.c: see json.h. */
#include "json.h"

#include <math.h>

static void key(json_writer *w, const char *k)
{
    if (!w->first[w->depth]) {
        fputs(", ", w->out);
    }
    w->first[w->depth] = 0;
    if (k != NULL) {
        fputc('"', w->out);
        fputs(k, w->out); /* keys are the program's own identifiers: nothing to escape */
        fputs("\": ", w->out);
    }
}

static void open_nested(json_writer *w, const char *k, char bracket)
{
    key(w, k);
    fputc(bracket, w->out);
    if (w->depth < 7) {
        w->depth += 1;
    }
    w->first[w->depth] = 1;
}

void json_begin(json_writer *w, FILE *out)
{
    w->out = out;
    w->depth = 0;
    w->first[0] = 1;
    fputc('{', out);
}

void json_object(json_writer *w, const char *k)
{
    open_nested(w, k, '{');
}

void json_array(json_writer *w, const char *k)
{
    open_nested(w, k, '[');
}

void json_close(json_writer *w)
{
    fputc('}', w->out);
    w->depth = w->depth > 0 ? w->depth - 1 : 0;
}

void json_close_array(json_writer *w)
{
    fputc(']', w->out);
    w->depth = w->depth > 0 ? w->depth - 1 : 0;
}

void json_end(json_writer *w)
{
    while (w->depth > 0) {
        json_close(w);
    }
    fputs("}\n", w->out);
    fflush(w->out);
}

void json_str(json_writer *w, const char *k, const char *value)
{
    const char *p;
    key(w, k);
    fputc('"', w->out);
    for (p = value; *p != '\0'; ++p) {
        const unsigned char ch = (unsigned char)*p;
        if (ch == '"' || ch == '\\') {
            fputc('\\', w->out);
            fputc((int)ch, w->out);
        } else if (ch < 0x20) {
            fprintf(w->out, "\\u%04x", ch);
        } else {
            fputc((int)ch, w->out);
        }
    }
    fputc('"', w->out);
}

void json_num(json_writer *w, const char *k, double value)
{
    key(w, k);
    if (isfinite(value)) {
        fprintf(w->out, "%.9g", value);
    } else {
        fputs("null", w->out);
    }
}

void json_fixed(json_writer *w, const char *k, double value, int decimals)
{
    key(w, k);
    if (isfinite(value)) {
        fprintf(w->out, "%.*f", decimals, value);
    } else {
        fputs("null", w->out);
    }
}

void json_uint(json_writer *w, const char *k, uint64_t value)
{
    key(w, k);
    fprintf(w->out, "%llu", (unsigned long long)value);
}

void json_int(json_writer *w, const char *k, long long value)
{
    key(w, k);
    fprintf(w->out, "%lld", value);
}

void json_bool(json_writer *w, const char *k, int value)
{
    key(w, k);
    fputs(value ? "true" : "false", w->out);
}
