/* robotfile.c: see robotfile.h. */
#include "robotfile.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- The JSON tree: every value of the text in one array, linked parent to children. ---- */

typedef enum { J_NULL, J_FALSE, J_TRUE, J_NUMBER, J_STRING, J_ARRAY, J_OBJECT } j_kind;

static const char *const kind_names[] = {"null",     "false",    "true",     "a number",
                                         "a string", "an array", "an object"};

typedef struct {
    uint8_t kind;
    int32_t line;
    int32_t next;          /* the next element or member of the same parent, or -1 */
    int32_t child;         /* the first element or member of an array or object, or -1 */
    uint32_t key, key_len; /* a member's key: its offset and length in the pool */
    union {
        double number;
        struct {
            uint32_t at, len; /* a string: its decoded bytes in the pool */
        } str;
    } v;
} j_value;

typedef struct {
    const char *text; /* len bytes, text[len] == '\0' */
    size_t len, pos;
    int32_t line;
    j_value *values;
    int32_t n, cap;
    char *pool; /* the strings and keys decoded, each NUL-terminated: no longer than the text */
    size_t pool_len;
    char *err;
    size_t err_cap;
} j_doc;

#define ISDIGIT(c) ((c) >= '0' && (c) <= '9')

static int32_t syntax(j_doc *d, const char *fmt, ...)
{
    char what[160];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(what, sizeof what, fmt, ap);
    va_end(ap);
    snprintf(d->err, d->err_cap, "line %ld: %s", (long)d->line, what);
    return -1;
}

/* "expected WHAT, found X", X the character at the parse position or the end of the file. */
static int32_t expected(j_doc *d, const char *what)
{
    const unsigned char c = (unsigned char)d->text[d->pos];
    if (d->pos >= d->len) {
        return syntax(d, "expected %s, found the end of the file", what);
    }
    if (c >= 0x20 && c < 0x7F) {
        return syntax(d, "expected %s, found '%c'", what, (int)c);
    }
    return syntax(d, "expected %s, found byte 0x%02x", what, (unsigned)c);
}

static void skip_space(j_doc *d)
{
    while (d->pos < d->len) {
        const char c = d->text[d->pos];
        if (c == '\n') {
            d->line += 1;
        } else if (c != ' ' && c != '\t' && c != '\r') {
            return;
        }
        d->pos += 1;
    }
}

static int32_t new_value(j_doc *d, j_kind kind)
{
    j_value *v;
    if (d->n >= d->cap) {
        return syntax(d, "more than %d values", ROBOTFILE_VALUES_MAX);
    }
    v = &d->values[d->n];
    memset(v, 0, sizeof *v);
    v->kind = (uint8_t)kind;
    v->line = d->line;
    v->next = -1;
    v->child = -1;
    return d->n++;
}

/* The bytes of one well-formed UTF-8 sequence at s (n bytes there), or 0: no overlong form, no
 * surrogate, nothing above U+10FFFF. */
static size_t utf8_length(const unsigned char *s, size_t n)
{
    const unsigned c = s[0];
    size_t need;
    size_t k;
    uint32_t cp;
    uint32_t least;
    if (c < 0x80u) {
        return 1;
    }
    if (c >= 0xC2u && c <= 0xDFu) {
        need = 1, cp = c & 0x1Fu, least = 0x80u;
    } else if ((c & 0xF0u) == 0xE0u) {
        need = 2, cp = c & 0x0Fu, least = 0x800u;
    } else if (c >= 0xF0u && c <= 0xF4u) {
        need = 3, cp = c & 0x07u, least = 0x10000u;
    } else {
        return 0;
    }
    if (n < need + 1) {
        return 0;
    }
    for (k = 1; k <= need; ++k) {
        if ((s[k] & 0xC0u) != 0x80u) {
            return 0;
        }
        cp = cp << 6 | (s[k] & 0x3Fu);
    }
    if (cp < least || cp > 0x10FFFFu || (cp >= 0xD800u && cp <= 0xDFFFu)) {
        return 0;
    }
    return need + 1;
}

static void put_utf8(j_doc *d, uint32_t cp)
{
    char *o = d->pool + d->pool_len;
    if (cp < 0x80u) {
        o[0] = (char)cp;
        d->pool_len += 1;
    } else if (cp < 0x800u) {
        o[0] = (char)(0xC0u | cp >> 6);
        o[1] = (char)(0x80u | (cp & 0x3Fu));
        d->pool_len += 2;
    } else if (cp < 0x10000u) {
        o[0] = (char)(0xE0u | cp >> 12);
        o[1] = (char)(0x80u | (cp >> 6 & 0x3Fu));
        o[2] = (char)(0x80u | (cp & 0x3Fu));
        d->pool_len += 3;
    } else {
        o[0] = (char)(0xF0u | cp >> 18);
        o[1] = (char)(0x80u | (cp >> 12 & 0x3Fu));
        o[2] = (char)(0x80u | (cp >> 6 & 0x3Fu));
        o[3] = (char)(0x80u | (cp & 0x3Fu));
        d->pool_len += 4;
    }
}

/* Four hex digits after "\u" at the parse position; -1 when they are not. */
static long hex4(const j_doc *d)
{
    long value = 0;
    int k;
    for (k = 0; k < 4; ++k) {
        const char c = d->text[d->pos + 2 + (size_t)k]; /* stops at the final NUL */
        const int digit = ISDIGIT(c)               ? c - '0'
                          : (c >= 'a' && c <= 'f') ? c - 'a' + 10
                          : (c >= 'A' && c <= 'F') ? c - 'A' + 10
                                                   : -1;
        if (digit < 0) {
            return -1;
        }
        value = value * 16 + digit;
    }
    return value;
}

/* One "\u" escape (two for a surrogate pair) at the parse position, into the pool. 0, or -1. */
static int unicode_escape(j_doc *d)
{
    long cp = hex4(d);
    if (cp < 0) {
        return (int)syntax(d, "a \\u escape needs four hex digits");
    }
    d->pos += 6;
    if (cp >= 0xD800 && cp <= 0xDBFF) {
        const long low = d->text[d->pos] == '\\' && d->text[d->pos + 1] == 'u' ? hex4(d) : -1;
        if (low < 0xDC00 || low > 0xDFFF) {
            return (int)syntax(d, "a \\u escape of a high surrogate without its low one");
        }
        d->pos += 6;
        cp = 0x10000 + ((cp - 0xD800) << 10) + (low - 0xDC00);
    } else if (cp >= 0xDC00 && cp <= 0xDFFF) {
        return (int)syntax(d, "a \\u escape of a lone low surrogate");
    } else if (cp == 0) {
        return (int)syntax(d, "\\u0000 in a string");
    }
    put_utf8(d, (uint32_t)cp);
    return 0;
}

/* One escape sequence at the parse position (a backslash), into the pool. 0, or -1. */
static int escape(j_doc *d)
{
    static const char from[] = "\"\\/bfnrt";
    static const char to[] = "\"\\/\b\f\n\r\t";
    const char c = d->text[d->pos + 1];
    const char *hit = c != '\0' ? strchr(from, c) : NULL;
    if (c == 'u') {
        return unicode_escape(d);
    }
    if (hit == NULL) {
        d->pos += 1;
        return (int)expected(d, "an escape (\\\" \\\\ \\/ \\b \\f \\n \\r \\t \\u)");
    }
    d->pool[d->pool_len++] = to[hit - from];
    d->pos += 2;
    return 0;
}

/* The string at the parse position (a quote), decoded into the pool, NUL-terminated: its offset
 * and length there. 0, or -1. */
static int parse_string(j_doc *d, uint32_t *at, uint32_t *len)
{
    *at = (uint32_t)d->pool_len;
    d->pos += 1;
    for (;;) {
        const unsigned char c = (unsigned char)d->text[d->pos];
        if (d->pos >= d->len) {
            return (int)syntax(d, "a string is not closed (the file ends inside it)");
        }
        if (c == '"') {
            break;
        }
        if (c < 0x20u) {
            return (int)syntax(d, "a control character (byte 0x%02x) in a string", (unsigned)c);
        }
        if (c == '\\') {
            if (escape(d) != 0) {
                return -1;
            }
        } else {
            const size_t n = utf8_length((const unsigned char *)d->text + d->pos, d->len - d->pos);
            if (n == 0) {
                return (int)syntax(d, "a string is not valid UTF-8 (byte 0x%02x)", (unsigned)c);
            }
            memcpy(d->pool + d->pool_len, d->text + d->pos, n);
            d->pool_len += n;
            d->pos += n;
        }
    }
    d->pos += 1;
    *len = (uint32_t)(d->pool_len - *at);
    d->pool[d->pool_len++] = '\0';
    return 0;
}

/* The number at the parse position: JSON's grammar, then strtod. 0, or -1. */
static int parse_number(j_doc *d, double *out)
{
    const char *t = d->text;
    size_t p = d->pos;
    char *end = NULL;
    p += t[p] == '-' ? 1u : 0u;
    if (!ISDIGIT(t[p])) {
        d->pos = p;
        return (int)expected(d, "a digit");
    }
    if (t[p] == '0' && ISDIGIT(t[p + 1])) {
        return (int)syntax(d, "a number with a leading zero");
    }
    while (ISDIGIT(t[p])) {
        ++p;
    }
    if (t[p] == '.') {
        ++p;
        if (!ISDIGIT(t[p])) {
            d->pos = p;
            return (int)expected(d, "a digit after '.'");
        }
        while (ISDIGIT(t[p])) {
            ++p;
        }
    }
    if (t[p] == 'e' || t[p] == 'E') {
        p += t[p + 1] == '+' || t[p + 1] == '-' ? 2u : 1u;
        if (!ISDIGIT(t[p])) {
            d->pos = p;
            return (int)expected(d, "a digit in the exponent");
        }
        while (ISDIGIT(t[p])) {
            ++p;
        }
    }
    errno = 0;
    *out = strtod(t + d->pos, &end);
    if (end != t + p) {
        return (int)syntax(d, "a number strtod does not read as JSON does");
    }
    if (isinf(*out)) {
        return (int)syntax(d, "the number %.*s is out of range (beyond a double)",
                           (int)(p - d->pos > 40 ? 40 : p - d->pos), t + d->pos);
    }
    d->pos = p;
    return 0;
}

static bool starts(const j_doc *d, const char *word)
{
    return strncmp(d->text + d->pos, word, strlen(word)) == 0;
}

static int32_t parse_value(j_doc *d, int depth);

/* The elements of an array or the members of an object at the parse position (its bracket),
 * linked under self. self, or -1. */
static int32_t parse_members(j_doc *d, int32_t self, int depth, bool object)
{
    const char close = object ? '}' : ']';
    int32_t last = -1;
    d->pos += 1;
    skip_space(d);
    if (d->pos < d->len && d->text[d->pos] == close) {
        d->pos += 1;
        return self;
    }
    for (;;) {
        uint32_t key = 0;
        uint32_t key_len = 0;
        int32_t member;
        if (object) {
            if (d->pos >= d->len || d->text[d->pos] != '"') {
                return expected(d, last < 0 ? "a key (a string) or '}'" : "a key (a string)");
            }
            if (parse_string(d, &key, &key_len) != 0) {
                return -1;
            }
            skip_space(d);
            if (d->pos >= d->len || d->text[d->pos] != ':') {
                return expected(d, "':' after a key");
            }
            d->pos += 1;
        }
        member = parse_value(d, depth + 1);
        if (member < 0) {
            return -1;
        }
        d->values[member].key = key;
        d->values[member].key_len = key_len;
        if (last < 0) {
            d->values[self].child = member;
        } else {
            d->values[last].next = member;
        }
        last = member;
        skip_space(d);
        if (d->pos < d->len && d->text[d->pos] == ',') {
            d->pos += 1;
            skip_space(d);
        } else if (d->pos < d->len && d->text[d->pos] == close) {
            d->pos += 1;
            return self;
        } else {
            return expected(d, object ? "',' or '}'" : "',' or ']'");
        }
    }
}

/* The literal word at the parse position as a value of kind. Its index, or -1. */
static int32_t literal(j_doc *d, j_kind kind, const char *word)
{
    const int32_t self = new_value(d, kind);
    if (self >= 0) {
        d->pos += strlen(word);
    }
    return self;
}

/* One value at the parse position (after white space), at nesting depth. Its index, or -1. */
static int32_t parse_value(j_doc *d, int depth)
{
    char c;
    int32_t self;
    skip_space(d);
    c = d->text[d->pos];
    if (d->pos < d->len && (c == '{' || c == '[')) {
        if (depth >= ROBOTFILE_DEPTH_MAX) {
            return syntax(d, "arrays and objects nested deeper than %d levels",
                          ROBOTFILE_DEPTH_MAX);
        }
        self = new_value(d, c == '{' ? J_OBJECT : J_ARRAY);
        return self < 0 ? -1 : parse_members(d, self, depth, c == '{');
    }
    if (d->pos < d->len && c == '"') {
        self = new_value(d, J_STRING);
        if (self < 0 || parse_string(d, &d->values[self].v.str.at, &d->values[self].v.str.len)) {
            return -1;
        }
        return self;
    }
    if (starts(d, "NaN") || starts(d, "Infinity") || starts(d, "-Infinity")) {
        return syntax(d, "NaN and Infinity are not JSON numbers");
    }
    if (d->pos < d->len && (c == '-' || ISDIGIT(c))) {
        self = new_value(d, J_NUMBER);
        if (self < 0 || parse_number(d, &d->values[self].v.number) != 0) {
            return -1;
        }
        return self;
    }
    if (starts(d, "true")) {
        return literal(d, J_TRUE, "true");
    }
    if (starts(d, "false")) {
        return literal(d, J_FALSE, "false");
    }
    if (starts(d, "null")) {
        return literal(d, J_NULL, "null");
    }
    return expected(d, "a value");
}

/* ---- The robot file's schema over the tree. ---- */

typedef struct {
    const j_doc *d;
    char *err;
    size_t cap;
} reader;

#define PATH_LEN 48

static const j_value *at(const reader *r, int32_t i)
{
    return &r->d->values[i];
}

static const char *string_of(const reader *r, int32_t i)
{
    return r->d->pool + at(r, i)->v.str.at;
}

/* "PATH: what" (or "what" at the top level) into err. Returns -1. */
static int refuse(reader *r, const char *path, const char *fmt, ...)
{
    char what[160];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(what, sizeof what, fmt, ap);
    va_end(ap);
    snprintf(r->err, r->cap, "%s%s%s", path, path[0] != '\0' ? ": " : "", what);
    return -1;
}

/* A string of the file shown in a refusal: its first 24 characters, control characters as '?'. */
static void shown(char out[32], const char *s)
{
    size_t k;
    for (k = 0; k < 24 && s[k] != '\0'; ++k) {
        out[k] = (unsigned char)s[k] < 0x20u ? '?' : s[k];
    }
    while (k > 0 && s[k] != '\0' && ((unsigned char)s[k] & 0xC0u) == 0x80u) {
        --k; /* cut before a character, not inside its UTF-8 sequence */
    }
    snprintf(out + k, 32 - k, "%s", s[k] != '\0' ? "..." : "");
}

/* x in the fewest significant digits that read back as x (15 to 17), for a refusal. */
static const char *num(char out[32], double x)
{
    int digits;
    for (digits = 15; digits < 17; ++digits) {
        snprintf(out, 32, "%.*g", digits, x);
        if (strtod(out, NULL) == x) {
            return out;
        }
    }
    snprintf(out, 32, "%.17g", x);
    return out;
}

/* path.key, or path[k]: the schema's paths are short (joints[5].acceleration), a longer one is
 * cut */
static void join(char out[PATH_LEN], const char *path, const char *key)
{
    if (snprintf(out, PATH_LEN, "%s%s%s", path, path[0] != '\0' ? "." : "", key) >= PATH_LEN) {
        out[PATH_LEN - 1] = '\0';
    }
}

static void indexed(char out[PATH_LEN], const char *path, int k)
{
    if (snprintf(out, PATH_LEN, "%s[%d]", path, k) >= PATH_LEN) {
        out[PATH_LEN - 1] = '\0';
    }
}

/* The member key of the object obj (at path): its index into *out, -1 when absent (refused
 * when required). 0, or -1 after refusing (absent and required, or the key twice). */
static int member(reader *r, int32_t obj, const char *path, const char *key, bool required,
                  int32_t *out)
{
    const size_t n = strlen(key);
    int32_t i;
    *out = -1;
    for (i = at(r, obj)->child; i >= 0; i = at(r, i)->next) {
        if (at(r, i)->key_len == n && memcmp(r->d->pool + at(r, i)->key, key, n) == 0) {
            if (*out >= 0) {
                return refuse(r, path, "the key '%s' appears twice (lines %ld and %ld)", key,
                              (long)at(r, *out)->line, (long)at(r, i)->line);
            }
            *out = i;
        }
    }
    if (*out < 0 && required) {
        return refuse(r, path, "missing key '%s'", key);
    }
    return 0;
}

static int kind_is(reader *r, int32_t i, const char *path, j_kind kind)
{
    if (at(r, i)->kind != kind) {
        return refuse(r, path, "expected %s, found %s", kind_names[kind],
                      kind_names[at(r, i)->kind]);
    }
    return 0;
}

/* A number within [lo, hi] ((lo, hi] when lo_open). 0, or -1 after refusing. */
static int number(reader *r, int32_t i, const char *path, double lo, double hi, bool lo_open,
                  double *out)
{
    double x;
    if (kind_is(r, i, path, J_NUMBER) != 0) {
        return -1;
    }
    x = at(r, i)->v.number;
    if ((lo_open ? !(x > lo) : !(x >= lo)) || !(x <= hi)) {
        char shown_x[32];
        return refuse(r, path, "%s is out of range %s%g, %g]", num(shown_x, x), lo_open ? "(" : "[",
                      lo, hi);
    }
    *out = x;
    return 0;
}

/* An array of exactly n numbers, each within [lo, hi]. 0, or -1 after refusing. */
static int numbers(reader *r, int32_t i, const char *path, int n, double lo, double hi, double *out)
{
    char sub[PATH_LEN];
    int32_t e;
    int k = 0;
    if (kind_is(r, i, path, J_ARRAY) != 0) {
        return -1;
    }
    for (e = at(r, i)->child; e >= 0; e = at(r, e)->next, ++k) {
        if (k == n) {
            return refuse(r, path, "more than %d numbers", n);
        }
        indexed(sub, path, k);
        if (number(r, e, sub, lo, hi, false, &out[k]) != 0) {
            return -1;
        }
    }
    return k == n ? 0 : refuse(r, path, "%d numbers, expected %d", k, n);
}

/* The string member key of obj, shorter than cap, into out. 0, or -1 after refusing. */
static int text(reader *r, int32_t obj, const char *path, const char *key, char *out, size_t cap)
{
    char sub[PATH_LEN];
    int32_t i;
    join(sub, path, key);
    if (member(r, obj, path, key, true, &i) != 0 || kind_is(r, i, sub, J_STRING) != 0) {
        return -1;
    }
    if (at(r, i)->v.str.len >= cap) {
        return refuse(r, sub, "longer than %d bytes", (int)cap - 1);
    }
    memcpy(out, string_of(r, i), at(r, i)->v.str.len + 1);
    return 0;
}

/* The string member key of obj, one of names[0 .. n - 1] (listed, for the refusal, in list): its
 * index into *out. 0, or -1 after refusing. */
static int choice(reader *r, int32_t obj, const char *path, const char *key,
                  const char *const *names, int n, const char *list, int *out)
{
    char sub[PATH_LEN];
    char show[32];
    int32_t i;
    int k;
    join(sub, path, key);
    if (member(r, obj, path, key, true, &i) != 0 || kind_is(r, i, sub, J_STRING) != 0) {
        return -1;
    }
    for (k = 0; k < n; ++k) {
        if (strcmp(string_of(r, i), names[k]) == 0) {
            *out = k;
            return 0;
        }
    }
    shown(show, string_of(r, i));
    return refuse(r, sub, "'%s' is not %s", show, list);
}

/* A rotation: orthonormal with determinant +1, within ROBOTFILE_ROTATION_TOL. 0, or -1. */
static int check_rotation(reader *r, const char *path, const double m[3][3])
{
    double worst = 0.0;
    double det;
    int i;
    int j;
    for (i = 0; i < 3; ++i) {
        for (j = 0; j < 3; ++j) {
            const double dot = m[0][i] * m[0][j] + m[1][i] * m[1][j] + m[2][i] * m[2][j];
            const double off = fabs(dot - (i == j ? 1.0 : 0.0));
            worst = off > worst ? off : worst;
        }
    }
    if (worst > ROBOTFILE_ROTATION_TOL) {
        return refuse(r, path, "not orthonormal (R^T R is %.3g from I; tolerance %g)", worst,
                      ROBOTFILE_ROTATION_TOL);
    }
    det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
          m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
          m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    if (fabs(det - 1.0) > ROBOTFILE_ROTATION_TOL) {
        return refuse(r, path, "a reflection (determinant %.3g), not a rotation", det);
    }
    return 0;
}

/* The frame member key of obj: {"rotation": 3 rows of 3, "position": 3}. 0, or -1. */
static int frame(reader *r, int32_t obj, const char *key, robotfile_frame *out)
{
    char path[PATH_LEN];
    char sub[PATH_LEN];
    char row[PATH_LEN];
    int32_t f;
    int32_t rot;
    int32_t pos;
    int32_t e;
    int k = 0;
    join(path, "", key);
    if (member(r, obj, "", key, true, &f) != 0 || kind_is(r, f, path, J_OBJECT) != 0 ||
        member(r, f, path, "rotation", true, &rot) != 0 ||
        member(r, f, path, "position", true, &pos) != 0) {
        return -1;
    }
    join(sub, path, "rotation");
    if (kind_is(r, rot, sub, J_ARRAY) != 0) {
        return -1;
    }
    for (e = at(r, rot)->child; e >= 0; e = at(r, e)->next, ++k) {
        if (k == 3) {
            return refuse(r, sub, "more than 3 rows");
        }
        indexed(row, sub, k);
        if (numbers(r, e, row, 3, -2.0, 2.0, out->rotation[k]) != 0) {
            return -1;
        }
    }
    if (k != 3) {
        return refuse(r, sub, "%d rows, expected 3", k);
    }
    if (check_rotation(r, sub, (const double(*)[3])out->rotation) != 0) {
        return -1;
    }
    join(sub, path, "position");
    return numbers(r, pos, sub, 3, -ROBOTFILE_LENGTH_MAX, ROBOTFILE_LENGTH_MAX, out->position);
}

/* An optional limit member key of joint obj: absent or null gives 0, else a number > 0. */
static int optional_rate(reader *r, int32_t obj, const char *path, const char *key, double *out)
{
    char sub[PATH_LEN];
    int32_t i;
    *out = 0.0;
    join(sub, path, key);
    if (member(r, obj, path, key, false, &i) != 0) {
        return -1;
    }
    if (i < 0 || at(r, i)->kind == J_NULL) {
        return 0;
    }
    return number(r, i, sub, 0.0, ROBOTFILE_RATE_MAX, true, out);
}

/* A required number member key of obj within [lo, hi] ((lo, hi] when lo_open). 0, or -1. */
static int field(reader *r, int32_t obj, const char *path, const char *key, double lo, double hi,
                 bool lo_open, double *out)
{
    char sub[PATH_LEN];
    int32_t i;
    join(sub, path, key);
    if (member(r, obj, path, key, true, &i) != 0) {
        return -1;
    }
    return number(r, i, sub, lo, hi, lo_open, out);
}

/* joints[k], the element j, into f. 0, or -1 after refusing. */
static int read_joint(reader *r, int32_t j, int k, robotfile *f)
{
    static const char *const types[] = {"revolute", "prismatic"};
    const double big = ROBOTFILE_LENGTH_MAX;
    char path[PATH_LEN];
    char sub[PATH_LEN];
    int32_t i;
    int type = 0;
    double norm;
    indexed(path, "joints", k);
    if (kind_is(r, j, path, J_OBJECT) != 0 ||
        text(r, j, path, "name", f->joint_name[k], ROBOTFILE_NAME_MAX) != 0 ||
        choice(r, j, path, "type", types, 2, "revolute or prismatic", &type) != 0) {
        return -1;
    }
    f->prismatic = (uint8_t)(f->prismatic | (type == 1 ? 1u << k : 0u));
    join(sub, path, "axis");
    if (member(r, j, path, "axis", true, &i) != 0 || numbers(r, i, sub, 3, -big, big, f->axis[k])) {
        return -1;
    }
    norm = sqrt(f->axis[k][0] * f->axis[k][0] + f->axis[k][1] * f->axis[k][1] +
                f->axis[k][2] * f->axis[k][2]);
    if (!(norm >= 1e-9)) {
        return refuse(r, sub, "zero length");
    }
    f->axis[k][0] /= norm, f->axis[k][1] /= norm, f->axis[k][2] /= norm;
    join(sub, path, "point");
    if (member(r, j, path, "point", true, &i) != 0 ||
        numbers(r, i, sub, 3, -big, big, f->point[k]) != 0 ||
        field(r, j, path, "lower", -big, big, false, &f->lower[k]) != 0 ||
        field(r, j, path, "upper", -big, big, false, &f->upper[k]) != 0) {
        return -1;
    }
    if (f->lower[k] > f->upper[k]) {
        char lo[32];
        char hi[32];
        return refuse(r, path, "lower %s > upper %s", num(lo, f->lower[k]), num(hi, f->upper[k]));
    }
    if (field(r, j, path, "velocity", 0.0, ROBOTFILE_RATE_MAX, true, &f->velocity[k]) != 0 ||
        optional_rate(r, j, path, "acceleration", &f->acceleration[k]) != 0) {
        return -1;
    }
    return optional_rate(r, j, path, "jerk", &f->jerk[k]);
}

/* The optional "home": six numbers, each within its joint's limits. 0, or -1. */
static int read_home(reader *r, int32_t root, robotfile *f)
{
    char sub[PATH_LEN];
    int32_t i;
    int k;
    f->has_home = false;
    if (member(r, root, "", "home", false, &i) != 0) {
        return -1;
    }
    if (i < 0 || at(r, i)->kind == J_NULL) {
        return 0;
    }
    if (numbers(r, i, "home", LSVD_JOINTS, -ROBOTFILE_LENGTH_MAX, ROBOTFILE_LENGTH_MAX, f->home) !=
        0) {
        return -1;
    }
    for (k = 0; k < LSVD_JOINTS; ++k) {
        if (f->home[k] < f->lower[k] || f->home[k] > f->upper[k]) {
            char x[32];
            char lo[32];
            char hi[32];
            indexed(sub, "home", k);
            return refuse(r, sub, "%s is outside joints[%d]'s limits [%s, %s]", num(x, f->home[k]),
                          k, num(lo, f->lower[k]), num(hi, f->upper[k]));
        }
    }
    f->has_home = true;
    return 0;
}

/* The format and the version: a file of another kind or version is refused first. 0, or -1. */
static int read_header(reader *r, int32_t root)
{
    static const char *const formats[] = {"lsvd-robot"};
    int32_t i;
    int which;
    if (kind_is(r, root, "", J_OBJECT) != 0 ||
        choice(r, root, "", "format", formats, 1, "\"lsvd-robot\"", &which) != 0 ||
        member(r, root, "", "version", true, &i) != 0 || kind_is(r, i, "version", J_NUMBER) != 0) {
        return -1;
    }
    if (at(r, i)->v.number != ROBOTFILE_VERSION) {
        char v[32];
        return refuse(r, "version", "%s is not supported (this reader reads version %d)",
                      num(v, at(r, i)->v.number), ROBOTFILE_VERSION);
    }
    return 0;
}

/* The whole file, the tree's root value root, into *f. 0, or -1 after refusing. */
static int read_robot(reader *r, int32_t root, robotfile *f)
{
    static const char *const structures[] = {"pks", "scara"};
    int32_t joints;
    int32_t e;
    int structure = 0;
    int k = 0;
    memset(f, 0, sizeof *f);
    if (read_header(r, root) != 0 || text(r, root, "", "name", f->name, sizeof f->name) != 0 ||
        choice(r, root, "", "structure", structures, 2, "pks or scara", &structure) != 0 ||
        member(r, root, "", "joints", true, &joints) != 0 ||
        kind_is(r, joints, "joints", J_ARRAY) != 0) {
        return -1;
    }
    f->structure = structure == 0 ? LSVD_PKS : LSVD_SCARA;
    for (e = at(r, joints)->child; e >= 0; e = at(r, e)->next) {
        ++k;
    }
    if (k != LSVD_JOINTS) {
        return refuse(r, "joints", "%d joints, a robot file has %d", k, LSVD_JOINTS);
    }
    for (k = 0, e = at(r, joints)->child; e >= 0; e = at(r, e)->next, ++k) {
        if (read_joint(r, e, k, f) != 0) {
            return -1;
        }
    }
    if (frame(r, root, "flange", &f->flange) != 0 || frame(r, root, "tool", &f->tool) != 0 ||
        frame(r, root, "mount", &f->mount) != 0) {
        return -1;
    }
    return read_home(r, root, f);
}

int robotfile_parse(const char *text, size_t len, robotfile *out, char *err, size_t cap)
{
    j_doc d;
    reader r;
    robotfile *f;
    int32_t root;
    int rc = -1;
    memset(&d, 0, sizeof d);
    d.err = err;
    d.err_cap = cap;
    d.line = 1;
    if (text == NULL || text[len] != '\0' || len > (size_t)ROBOTFILE_SIZE_MAX) {
        snprintf(err, cap, "larger than %ld bytes, or not NUL-terminated", ROBOTFILE_SIZE_MAX);
        return -1;
    }
    d.text = text;
    d.len = len;
    d.cap = len + 1 < (size_t)ROBOTFILE_VALUES_MAX ? (int32_t)(len + 1) : ROBOTFILE_VALUES_MAX;
    d.values = malloc((size_t)d.cap * sizeof *d.values);
    d.pool = malloc(len + 1);
    f = malloc(sizeof *f);
    if (d.values == NULL || d.pool == NULL || f == NULL) {
        snprintf(err, cap, "out of memory");
    } else {
        root = parse_value(&d, 0);
        skip_space(&d);
        if (root >= 0 && d.pos < d.len) {
            root = expected(&d, "the end of the file after the JSON value");
        }
        r.d = &d;
        r.err = err;
        r.cap = cap;
        if (root >= 0 && read_robot(&r, root, f) == 0) {
            *out = *f;
            rc = 0;
        }
    }
    free(d.values);
    free(d.pool);
    free(f);
    return rc;
}

int robotfile_load(const char *path, robotfile *out, char *err, size_t cap)
{
    char *buffer = malloc((size_t)ROBOTFILE_SIZE_MAX + 2);
    FILE *fp = buffer != NULL ? fopen(path, "rb") : NULL;
    size_t n = 0;
    int rc = -1;
    if (buffer == NULL) {
        snprintf(err, cap, "out of memory");
    } else if (fp == NULL) {
        snprintf(err, cap, "cannot open it: %s", strerror(errno));
    } else {
        n = fread(buffer, 1, (size_t)ROBOTFILE_SIZE_MAX + 1, fp);
        if (ferror(fp)) {
            snprintf(err, cap, "cannot read it: %s", strerror(errno));
        } else if (n > (size_t)ROBOTFILE_SIZE_MAX) {
            snprintf(err, cap, "larger than %ld bytes", ROBOTFILE_SIZE_MAX);
        } else {
            buffer[n] = '\0';
            rc = robotfile_parse(buffer, n, out, err, cap);
        }
    }
    if (fp != NULL) {
        fclose(fp);
    }
    free(buffer);
    return rc;
}

/* ---- The firmware's robot. ---- */

/* The TCP at q = 0 in the base frame, flange * tool (double, then rounded once to real_t), and
 * the mount, as the firmware's row-major arrays. */
static void tcp_and_mount(const robotfile *f, real_t tcp_r[9], real_t tcp_p[3], real_t mount_r[9],
                          real_t mount_p[3])
{
    int i;
    int j;
    for (i = 0; i < 3; ++i) {
        const double *fr = f->flange.rotation[i];
        for (j = 0; j < 3; ++j) {
            tcp_r[3 * i + j] =
                (real_t)(fr[0] * f->tool.rotation[0][j] + fr[1] * f->tool.rotation[1][j] +
                         fr[2] * f->tool.rotation[2][j]);
            mount_r[3 * i + j] = (real_t)f->mount.rotation[i][j];
        }
        tcp_p[i] = (real_t)(f->flange.position[i] + fr[0] * f->tool.position[0] +
                            fr[1] * f->tool.position[1] + fr[2] * f->tool.position[2]);
        mount_p[i] = (real_t)f->mount.position[i];
    }
}

int robotfile_build(const robotfile *f, lsvd_robot *robot, char *err, size_t cap)
{
    lsvd_robot r;
    real_t axis[3 * LSVD_JOINTS];
    real_t point[3 * LSVD_JOINTS];
    real_t tcp_r[9];
    real_t tcp_p[3];
    real_t mount_r[9];
    real_t mount_p[3];
    int i;
    int j;
    int rc;
    for (i = 0; i < LSVD_JOINTS; ++i) {
        for (j = 0; j < 3; ++j) {
            axis[3 * i + j] = (real_t)f->axis[i][j];
            point[3 * i + j] = (real_t)f->point[i][j];
        }
    }
    tcp_and_mount(f, tcp_r, tcp_p, mount_r, mount_p);
    /* the firmware's constructor turns joint 1's axis to +z and folds the turn into the mount */
    rc = lsvd_robot_from_joints(&r, f->structure, f->prismatic, axis, point, tcp_r, tcp_p, mount_r,
                                mount_p);
    if (rc == LSVD_OK) {
        for (i = 0; i < LSVD_JOINTS; ++i) {
            r.q_min[i] = (real_t)f->lower[i];
            r.q_max[i] = (real_t)f->upper[i];
            r.qdot_max[i] = (real_t)f->velocity[i];
            r.qddot_max[i] = f->acceleration[i] > 0.0 ? (real_t)f->acceleration[i]
                                                      : r.qdot_max[i] / LSVD_JOINT_ACCEL_TIME;
            r.qdddot_max[i] =
                f->jerk[i] > 0.0 ? (real_t)f->jerk[i] : r.qddot_max[i] / LSVD_JOINT_JERK_TIME;
        }
        rc = lsvd_robot_finish(&r);
    }
    if (rc != LSVD_OK) {
        snprintf(err, cap, "the firmware refuses the robot: %s (code %d)", lsvd_error_text(rc), rc);
        return -1;
    }
    *robot = r;
    return 0;
}

void robotfile_home(const robotfile *f, const lsvd_robot *robot, double q[LSVD_JOINTS])
{
    int i;
    for (i = 0; i < LSVD_JOINTS; ++i) {
        const double lo = (double)robot->q_min[i];
        const double hi = (double)robot->q_max[i];
        double v = f->has_home ? f->home[i] : (lo <= 0.0 && 0.0 <= hi) ? 0.0 : 0.5 * (lo + hi);
        /* a home at a limit of the file stays within the limit rounded to real_t */
        v = v < lo ? lo : v > hi ? hi : v;
        q[i] = v;
    }
}
