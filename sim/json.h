/*
 * json.h: a small writer of one JSON object per line (the simulator's summary): keys are
 * written once, in order, with commas and nesting handled here.
 */
#ifndef SIM_JSON_H
#define SIM_JSON_H

#include <stdint.h>
#include <stdio.h>

typedef struct {
    FILE *out;
    int depth;
    int first[8]; /* no member written yet at this depth */
} json_writer;

void json_begin(json_writer *w, FILE *out);
void json_end(json_writer *w);                     /* closes every open object, then a newline */
void json_object(json_writer *w, const char *key); /* a nested object; closed by json_close */
void json_array(json_writer *w, const char *key);  /* a nested array; closed by json_close_array */
void json_close(json_writer *w);
void json_close_array(json_writer *w);
void json_str(json_writer *w, const char *key, const char *value); /* key NULL: array item */
void json_num(json_writer *w, const char *key, double value);      /* %.9g; non-finite: null */
void json_fixed(json_writer *w, const char *key, double value, int decimals);
void json_uint(json_writer *w, const char *key, uint64_t value);
void json_int(json_writer *w, const char *key, long long value);
void json_bool(json_writer *w, const char *key, int value);

#endif
