/* The .map reader (grammar in map.h). One forward pass over the text with
 * a fixed nesting depth (entity, brush, side), so no recursion; arrays grow
 * by doubling, so the whole parse is linear in the length of the text.
 * Every read checks the cursor against the end, so the text need not be
 * NUL-terminated. */
#include "map.h"

#include "mem.h"

#include <locale.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define BSP_MAP_FOUND_MAX 24   /* bytes of an offending token quoted in a message */

typedef struct bsp_map_parser {
    const char *p, *end;
    int line;
    int eof_line; /* line named by errors at the end of the text */
    bsp_map *m;
    size_t cap_entities, cap_brushes, cap_sides, cap_pairs;
    char *strings;
    size_t len_strings, cap_strings;
    size_t *offsets; /* key and value offsets into strings, two per pair */
    size_t cap_offsets;
    bsp_error *err;
} bsp_map_parser;

static int bsp_map_is_space(unsigned char c)
{
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f';
}

static int bsp_map_is_control(unsigned char c)
{
    return (c < 0x20 && !bsp_map_is_space(c)) || c == 0x7f;
}

/* Ends a number or an unquoted description: blanks, controls, structure. */
static int bsp_map_is_delim(unsigned char c)
{
    return bsp_map_is_space(c) || bsp_map_is_control(c) || c == '(' || c == ')' || c == '[' ||
           c == ']' || c == '{' || c == '}' || c == '"';
}

static int bsp_map_at_comment(const bsp_map_parser *ps, const char *q)
{
    return q + 1 < ps->end && q[0] == '/' && q[1] == '/';
}

/* Skips blanks and // comments; leaves the cursor at a token or the end. */
static void bsp_map_skip(bsp_map_parser *ps)
{
    while (ps->p < ps->end) {
        unsigned char c = (unsigned char)*ps->p;
        if (c == '\n') {
            ps->line++;
            ps->p++;
        } else if (bsp_map_is_space(c)) {
            ps->p++;
        } else if (bsp_map_at_comment(ps, ps->p)) {
            while (ps->p < ps->end && *ps->p != '\n')
                ps->p++;
        } else {
            return;
        }
    }
}

static int bsp_map_line_here(const bsp_map_parser *ps)
{
    return ps->p < ps->end ? ps->line : ps->eof_line;
}

/* A short description of the token at the cursor, for "found ..." */
static void bsp_map_found(const bsp_map_parser *ps, char *out, size_t size)
{
    const char *q = ps->p;
    if (q >= ps->end) {
        snprintf(out, size, "end of file");
        return;
    }
    unsigned char c = (unsigned char)*q;
    if (bsp_map_is_control(c)) {
        snprintf(out, size, "control character 0x%02x", c);
        return;
    }
    if (c == '(' || c == ')' || c == '[' || c == ']' || c == '{' || c == '}') {
        snprintf(out, size, "'%c'", c);
        return;
    }
    const char *s = q;
    size_t n = 0;
    int quoted = c == '"';
    if (quoted) {
        s++;
        while (s + n < ps->end && s[n] != '"' && s[n] != '\n' && !bsp_map_is_control((unsigned char)s[n]))
            n++;
    } else {
        while (s + n < ps->end && !bsp_map_is_delim((unsigned char)s[n]) && !bsp_map_at_comment(ps, s + n))
            n++;
    }
    int cut = n > BSP_MAP_FOUND_MAX;
    snprintf(out, size, "%s%.*s%s%s", quoted ? "'\"" : "'", (int)(cut ? BSP_MAP_FOUND_MAX : n), s,
             cut ? "..." : "", quoted ? "\"'" : "'");
}

/* "line N: expected <what>, found <token at cursor>" */
static int bsp_map_expected(bsp_map_parser *ps, const char *what)
{
    char found[BSP_MAP_FOUND_MAX + 32];
    bsp_map_found(ps, found, sizeof found);
    int line = bsp_map_line_here(ps);
    return bsp_fail(ps->err, BSP_ERR_PARSE, line, "line %d: expected %s, found %s", line, what, found);
}

static int bsp_map_nomem(bsp_map_parser *ps)
{
    return bsp_fail(ps->err, BSP_ERR_NOMEM, 0, "out of memory reading the map (near line %d)",
                    bsp_map_line_here(ps));
}

static int bsp_map_punct(bsp_map_parser *ps, char c, const char *what)
{
    bsp_map_skip(ps);
    if (ps->p < ps->end && *ps->p == c) {
        ps->p++;
        return BSP_OK;
    }
    return bsp_map_expected(ps, what);
}

/* Length of the number-shaped token at the cursor (0 if none). */
static size_t bsp_map_token_len(const bsp_map_parser *ps)
{
    size_t n = 0;
    while (ps->p + n < ps->end && !bsp_map_is_delim((unsigned char)ps->p[n]) &&
           !bsp_map_at_comment(ps, ps->p + n))
        n++;
    return n;
}

static int bsp_map_is_digit(char c)
{
    return c >= '0' && c <= '9';
}

/* [+-]? (digits [. digits*] | . digits) ([eE] [+-]? digits)? exactly. */
static int bsp_map_decimal_syntax(const char *s, size_t n, int integer)
{
    size_t i = 0, digits = 0;
    if (i < n && (s[i] == '+' || s[i] == '-'))
        i++;
    while (i < n && bsp_map_is_digit(s[i]))
        i++, digits++;
    if (integer)
        return digits > 0 && i == n;
    if (i < n && s[i] == '.') {
        i++;
        while (i < n && bsp_map_is_digit(s[i]))
            i++, digits++;
    }
    if (digits == 0)
        return 0;
    if (i < n && (s[i] == 'e' || s[i] == 'E')) {
        i++;
        if (i < n && (s[i] == '+' || s[i] == '-'))
            i++;
        size_t exp = 0;
        while (i < n && bsp_map_is_digit(s[i]))
            i++, exp++;
        if (exp == 0)
            return 0;
    }
    return i == n;
}

/* Clinger's fast path: with at most 15 significant digits the digits form
 * an exact double, and so does 10^k for k <= 22, so one multiplication or
 * division rounds correctly and equals strtod's result. Covers nearly
 * every number in real maps; returns 0 when it does not apply. */
static int bsp_map_decimal_fast(const char *s, size_t n, double *out)
{
    static const double pow10[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                     1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                     1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
    size_t i = 0;
    int negative = 0;
    if (s[i] == '+' || s[i] == '-')
        negative = s[i++] == '-';
    uint64_t mantissa = 0;
    int digits = 0, scale = 0;
    for (; i < n && bsp_map_is_digit(s[i]); i++) {
        if (mantissa == 0 && s[i] == '0')
            continue; /* leading zeros carry no digits */
        if (++digits > 15)
            return 0;
        mantissa = mantissa * 10 + (uint64_t)(s[i] - '0');
    }
    if (i < n && s[i] == '.')
        for (i++; i < n && bsp_map_is_digit(s[i]); i++) {
            scale--;
            if (mantissa == 0 && s[i] == '0')
                continue;
            if (++digits > 15)
                return 0;
            mantissa = mantissa * 10 + (uint64_t)(s[i] - '0');
        }
    if (i < n) { /* exponent */
        i++;
        int eneg = 0, e = 0;
        if (s[i] == '+' || s[i] == '-')
            eneg = s[i++] == '-';
        for (; i < n; i++) {
            if (e > 1000)
                return 0;
            e = e * 10 + (s[i] - '0');
        }
        scale += eneg ? -e : e;
    }
    double v = (double)mantissa;
    if (mantissa != 0) {
        if (scale < -22 || scale > 22)
            return 0;
        v = scale < 0 ? v / pow10[-scale] : v * pow10[scale];
    }
    *out = negative ? -v : v;
    return 1;
}

int bsp_map_decimal(const char *s, size_t n, double *out)
{
    if (!s || !bsp_map_decimal_syntax(s, n, 0))
        return BSP_MAP_NUMBER_SYNTAX;
    if (n > BSP_MAP_NUMBER_MAX)
        return BSP_MAP_NUMBER_LONG;
    double v;
    if (bsp_map_decimal_fast(s, n, &v)) {
        if (out)
            *out = v;
        return BSP_MAP_NUMBER_OK;
    }
    /* strtod reads the C library's current decimal point; the text always
     * uses '.', so put the locale's own in its place. */
    char buf[BSP_MAP_NUMBER_MAX + 16];
    const struct lconv *lc = localeconv();
    const char *dp = lc && lc->decimal_point && lc->decimal_point[0] ? lc->decimal_point : ".";
    size_t dpl = strlen(dp), k = 0;
    if (dpl > 8) {
        dp = ".";
        dpl = 1;
    }
    for (size_t i = 0; i < n; i++) {
        if (s[i] == '.') {
            memcpy(buf + k, dp, dpl);
            k += dpl;
        } else {
            buf[k++] = s[i];
        }
    }
    buf[k] = '\0';
    char *e = NULL;
    v = strtod(buf, &e);
    if (e != buf + k || !isfinite(v))
        return BSP_MAP_NUMBER_RANGE;
    if (out)
        *out = v;
    return BSP_MAP_NUMBER_OK;
}

/* Reads a decimal number; `what` names it for the message. Integers only
 * when integer is set (the value is then not needed: out is NULL). */
static int bsp_map_number(bsp_map_parser *ps, double *out, int integer, const char *what)
{
    bsp_map_skip(ps);
    size_t n = bsp_map_token_len(ps);
    int r;
    if (!integer)
        r = bsp_map_decimal(ps->p, n, out);
    else if (!bsp_map_decimal_syntax(ps->p, n, 1))
        r = BSP_MAP_NUMBER_SYNTAX;
    else
        r = n > BSP_MAP_NUMBER_MAX ? BSP_MAP_NUMBER_LONG : BSP_MAP_NUMBER_OK;
    if (r == BSP_MAP_NUMBER_SYNTAX) {
        char expected[96];
        snprintf(expected, sizeof expected, "%s (%s)", integer ? "integer" : "number", what);
        return bsp_map_expected(ps, expected);
    }
    if (r == BSP_MAP_NUMBER_LONG)
        return bsp_fail(ps->err, BSP_ERR_PARSE, ps->line, "line %d: number (%s) longer than %d characters",
                        ps->line, what, BSP_MAP_NUMBER_MAX);
    if (r == BSP_MAP_NUMBER_RANGE)
        return bsp_fail(ps->err, BSP_ERR_PARSE, ps->line, "line %d: number (%s) out of range: '%.*s'",
                        ps->line, what, (int)(n > BSP_MAP_FOUND_MAX ? BSP_MAP_FOUND_MAX : n), ps->p);
    ps->p += n;
    return BSP_OK;
}

/* A quoted string; its bytes are appended to the pool (NUL-terminated) and
 * their offset stored in *offset. */
static int bsp_map_string(bsp_map_parser *ps, size_t *offset, const char *what)
{
    bsp_map_skip(ps);
    if (ps->p >= ps->end || *ps->p != '"')
        return bsp_map_expected(ps, what);
    const char *s = ps->p + 1, *q = s;
    while (q < ps->end && *q != '"') {
        unsigned char c = (unsigned char)*q;
        if (c == '\n' || c == '\r')
            return bsp_fail(ps->err, BSP_ERR_PARSE, ps->line,
                            "line %d: expected closing '\"' of %s, found end of line", ps->line, what);
        if (bsp_map_is_control(c))
            return bsp_fail(ps->err, BSP_ERR_PARSE, ps->line,
                            "line %d: expected closing '\"' of %s, found control character 0x%02x",
                            ps->line, what, c);
        q++;
    }
    if (q >= ps->end)
        return bsp_fail(ps->err, BSP_ERR_PARSE, ps->line,
                        "line %d: expected closing '\"' of %s, found end of file", ps->line, what);
    size_t n = (size_t)(q - s);
    if (bsp_mem_reserve((void **)&ps->strings, &ps->cap_strings, ps->len_strings + n + 1, 1))
        return bsp_map_nomem(ps);
    memcpy(ps->strings + ps->len_strings, s, n);
    *offset = ps->len_strings;
    ps->len_strings += n;
    ps->strings[ps->len_strings++] = '\0';
    ps->p = q + 1;
    return BSP_OK;
}

static int bsp_map_texture(bsp_map_parser *ps, bsp_map_side *side)
{
    bsp_map_skip(ps);
    const char *s = ps->p;
    size_t n = 0;
    if (s < ps->end && *s == '"') {
        size_t off;
        int st = bsp_map_string(ps, &off, "the texture name");
        if (st)
            return st;
        /* the name was appended to the pool only to be read; take it back */
        n = strlen(ps->strings + off);
        ps->len_strings = off;
        s = ps->strings + off;
    } else {
        while (s + n < ps->end && !bsp_map_is_space((unsigned char)s[n]) && !bsp_map_is_control((unsigned char)s[n]))
            n++;
        int structural = n == 1 && strchr("()[]{}", s[0]) != NULL;
        if (n == 0 || structural)
            return bsp_map_expected(ps, "texture name");
        ps->p += n;
    }
    if (n >= BSP_MAP_TEXTURE_MAX)
        return bsp_fail(ps->err, BSP_ERR_PARSE, ps->line,
                        "line %d: texture name longer than %d characters: '%.*s...'", ps->line,
                        BSP_MAP_TEXTURE_MAX - 1, BSP_MAP_FOUND_MAX, s);
    memcpy(side->texture, s, n);
    side->texture[n] = '\0';
    return BSP_OK;
}

static int bsp_map_point(bsp_map_parser *ps, double p[3], int index)
{
    static const char *const before[3] = {"'(' before point 1", "'(' before point 2", "'(' before point 3"};
    static const char *const what[3][3] = {
        {"x of point 1", "y of point 1", "z of point 1"},
        {"x of point 2", "y of point 2", "z of point 2"},
        {"x of point 3", "y of point 3", "z of point 3"},
    };
    int st = bsp_map_punct(ps, '(', before[index]);
    for (int k = 0; k < 3 && !st; k++)
        st = bsp_map_number(ps, &p[k], 0, what[index][k]);
    if (!st)
        st = bsp_map_punct(ps, ')', "')' after point");
    return st;
}

/* Valve 220 texture axis: [ x y z offset ] */
static int bsp_map_axis(bsp_map_parser *ps, const char *const what[4])
{
    double v;
    int st = bsp_map_punct(ps, '[', "'[' before texture axis");
    for (int k = 0; k < 4 && !st; k++)
        st = bsp_map_number(ps, &v, 0, what[k]);
    if (!st)
        st = bsp_map_punct(ps, ']', "']' after texture axis");
    return st;
}

static int bsp_map_side_fields(bsp_map_parser *ps, bsp_map_side *side)
{
    int st = BSP_OK;
    for (int i = 0; i < 3 && !st; i++)
        st = bsp_map_point(ps, side->points[i], i);
    if (!st)
        st = bsp_map_texture(ps, side);
    if (st)
        return st;
    double v;
    bsp_map_skip(ps);
    if (ps->p < ps->end && *ps->p == '[') {
        static const char *const u[4] = {"texture u axis x", "texture u axis y", "texture u axis z",
                                         "texture u offset"};
        static const char *const w[4] = {"texture v axis x", "texture v axis y", "texture v axis z",
                                         "texture v offset"};
        side->valve220 = 1;
        st = bsp_map_axis(ps, u);
        if (!st)
            st = bsp_map_axis(ps, w);
        if (!st)
            st = bsp_map_number(ps, &v, 0, "texture rotation");
    } else {
        st = bsp_map_number(ps, &v, 0, "texture x offset");
        if (!st)
            st = bsp_map_number(ps, &v, 0, "texture y offset");
        if (!st)
            st = bsp_map_number(ps, &v, 0, "texture rotation");
    }
    if (!st)
        st = bsp_map_number(ps, &v, 0, "texture x scale");
    if (!st)
        st = bsp_map_number(ps, &v, 0, "texture y scale");
    if (st)
        return st;
    /* Quake 2's surface fields: all three or none */
    bsp_map_skip(ps);
    if (ps->p < ps->end && (bsp_map_is_digit(*ps->p) || *ps->p == '-' || *ps->p == '+' || *ps->p == '.')) {
        st = bsp_map_number(ps, NULL, 1, "surface contents");
        if (!st)
            st = bsp_map_number(ps, NULL, 1, "surface flags");
        if (!st)
            st = bsp_map_number(ps, NULL, 1, "surface value");
    }
    return st;
}

static int bsp_map_too_many(bsp_map_parser *ps, const char *what)
{
    return bsp_fail(ps->err, BSP_ERR_PARSE, ps->line, "line %d: more than %d %s", ps->line,
                    BSP_MAP_MAX_ITEMS, what);
}

/* The cursor is just past the brush's '{'. */
static int bsp_map_brush_body(bsp_map_parser *ps, int entity, int open_line)
{
    bsp_map *m = ps->m;
    if (m->num_brushes >= BSP_MAP_MAX_ITEMS)
        return bsp_map_too_many(ps, "brushes");
    if (bsp_mem_reserve((void **)&m->brushes, &ps->cap_brushes, (size_t)m->num_brushes + 1, sizeof *m->brushes))
        return bsp_map_nomem(ps);
    bsp_map_brush *b = &m->brushes[m->num_brushes];
    b->first_side = m->num_sides;
    b->num_sides = 0;
    b->entity = entity;
    b->line = open_line;
    for (;;) {
        bsp_map_skip(ps);
        if (ps->p < ps->end && *ps->p == '}') {
            ps->p++;
            break;
        }
        if (ps->p >= ps->end || *ps->p != '(') {
            char what[96];
            snprintf(what, sizeof what, "'(' to start a side or '}' to end the brush opened at line %d",
                     open_line);
            return bsp_map_expected(ps, what);
        }
        if (b->num_sides >= BSP_MAX_BRUSH_SIDES)
            return bsp_fail(ps->err, BSP_ERR_PARSE, ps->line, "line %d: brush opened at line %d has more than %d sides",
                            ps->line, open_line, BSP_MAX_BRUSH_SIDES);
        if (m->num_sides >= BSP_MAP_MAX_ITEMS)
            return bsp_map_too_many(ps, "sides");
        if (bsp_mem_reserve((void **)&m->sides, &ps->cap_sides, (size_t)m->num_sides + 1, sizeof *m->sides))
            return bsp_map_nomem(ps);
        bsp_map_side *side = &m->sides[m->num_sides];
        memset(side, 0, sizeof *side);
        side->line = ps->line;
        int st = bsp_map_side_fields(ps, side);
        if (st)
            return st;
        m->num_sides++;
        b->num_sides++;
    }
    m->num_brushes++;
    return BSP_OK;
}

static int bsp_map_pair_body(bsp_map_parser *ps)
{
    bsp_map *m = ps->m;
    if (m->num_pairs >= BSP_MAP_MAX_ITEMS)
        return bsp_map_too_many(ps, "key/value pairs");
    if (bsp_mem_reserve((void **)&m->pairs, &ps->cap_pairs, (size_t)m->num_pairs + 1, sizeof *m->pairs) ||
        bsp_mem_reserve((void **)&ps->offsets, &ps->cap_offsets, 2 * ((size_t)m->num_pairs + 1), sizeof *ps->offsets))
        return bsp_map_nomem(ps);
    size_t *off = &ps->offsets[2 * (size_t)m->num_pairs];
    int st = bsp_map_string(ps, &off[0], "the key");
    if (st)
        return st;
    char what[64 + BSP_MAP_FOUND_MAX];
    const char *key = ps->strings + off[0];
    size_t kl = strlen(key);
    snprintf(what, sizeof what, "quoted value after key \"%.*s%s\"", BSP_MAP_FOUND_MAX, key,
             kl > BSP_MAP_FOUND_MAX ? "..." : "");
    st = bsp_map_string(ps, &off[1], what);
    if (st)
        return st;
    m->pairs[m->num_pairs].key = NULL; /* pointers are set once the pool stops moving */
    m->pairs[m->num_pairs].value = NULL;
    m->num_pairs++;
    return BSP_OK;
}

/* a, any case, equals the lower-case name b (every caller's b is a
 * lower-case literal, so only a is folded). */
static int bsp_map_iequal(const char *a, const char *b)
{
    for (;; a++, b++) {
        char x = *a >= 'A' && *a <= 'Z' ? (char)(*a - 'A' + 'a') : *a;
        char y = *b;
        if (x != y)
            return 0;
        if (!x)
            return 1;
    }
}

/* classname of entity e while parsing (pair pointers not yet set). */
static const char *bsp_map_classname(const bsp_map_parser *ps, const bsp_map_entity *e)
{
    const char *found = NULL;
    for (int i = e->first_pair; i < e->first_pair + e->num_pairs; i++)
        if (strcmp(ps->strings + ps->offsets[2 * (size_t)i], "classname") == 0)
            found = ps->strings + ps->offsets[2 * (size_t)i + 1];
    return found;
}

/* Submodel numbers as qbsp assigns them: func_group and the solid detail
 * variants are merged into the world, the illusionary ones have no
 * collision, every other entity with brushes is its own model. */
static int bsp_map_classify(bsp_map_parser *ps, bsp_map_entity *e, int index)
{
    static const char *const world[] = {"func_group", "func_detail", "func_detail_wall",
                                        "func_detail_fence"};
    static const char *const none[] = {"func_illusionary", "func_detail_illusionary"};
    const char *cls = bsp_map_classname(ps, e);
    int is_world = cls && bsp_map_iequal(cls, "worldspawn");
    if (index == 0) {
        if (!is_world) {
            if (cls)
                return bsp_fail(ps->err, BSP_ERR_PARSE, e->line,
                                "line %d: expected the first entity to be worldspawn, found classname \"%.*s\"",
                                e->line, BSP_MAP_FOUND_MAX, cls);
            return bsp_fail(ps->err, BSP_ERR_PARSE, e->line,
                            "line %d: expected the first entity to be worldspawn, found no classname",
                            e->line);
        }
        e->submodel = 0;
        return BSP_OK;
    }
    if (is_world)
        return bsp_fail(ps->err, BSP_ERR_PARSE, e->line,
                        "line %d: expected one worldspawn entity, found a second one (the first opens at line %d)",
                        e->line, ps->m->entities[0].line);
    e->submodel = -1;
    if (e->num_brushes == 0)
        return BSP_OK;
    for (size_t i = 0; cls && i < sizeof none / sizeof none[0]; i++)
        if (bsp_map_iequal(cls, none[i]))
            return BSP_OK;
    for (size_t i = 0; cls && i < sizeof world / sizeof world[0]; i++)
        if (bsp_map_iequal(cls, world[i])) {
            e->submodel = 0;
            return BSP_OK;
        }
    e->submodel = ps->m->num_submodels++;
    return BSP_OK;
}

/* The cursor is at an entity's '{'. */
static int bsp_map_entity_body(bsp_map_parser *ps)
{
    bsp_map *m = ps->m;
    if (m->num_entities >= BSP_MAP_MAX_ITEMS)
        return bsp_map_too_many(ps, "entities");
    if (bsp_mem_reserve((void **)&m->entities, &ps->cap_entities, (size_t)m->num_entities + 1,
                        sizeof *m->entities))
        return bsp_map_nomem(ps);
    int index = m->num_entities;
    bsp_map_entity *e = &m->entities[index];
    e->line = ps->line;
    e->first_pair = m->num_pairs;
    e->num_pairs = 0;
    e->first_brush = m->num_brushes;
    e->num_brushes = 0;
    e->submodel = -1;
    ps->p++;
    for (;;) {
        bsp_map_skip(ps);
        int st;
        if (ps->p < ps->end && *ps->p == '}') {
            ps->p++;
            break;
        } else if (ps->p < ps->end && *ps->p == '{') {
            int open_line = ps->line;
            ps->p++;
            st = bsp_map_brush_body(ps, index, open_line);
        } else if (ps->p < ps->end && *ps->p == '"') {
            st = bsp_map_pair_body(ps);
        } else {
            char what[112];
            snprintf(what, sizeof what,
                     "a \"key\" \"value\" pair, '{' to start a brush or '}' to end the entity opened at line %d",
                     e->line);
            st = bsp_map_expected(ps, what);
        }
        if (st)
            return st;
    }
    e->num_pairs = m->num_pairs - e->first_pair;
    e->num_brushes = m->num_brushes - e->first_brush;
    m->num_entities++;
    return bsp_map_classify(ps, e, index);
}

static void bsp_map_release(bsp_map_parser *ps)
{
    bsp_map *m = ps->m;
    bsp_mem_free(m->entities);
    bsp_mem_free(m->brushes);
    bsp_mem_free(m->sides);
    bsp_mem_free(m->pairs);
    bsp_mem_free(ps->strings);
    bsp_mem_free(ps->offsets);
    memset(m, 0, sizeof *m);
    ps->strings = NULL;
    ps->offsets = NULL;
}

int bsp_map_parse(const char *text, size_t len, bsp_map *out, bsp_error *err)
{
    bsp_error_clear(err);
    if (!out)
        return bsp_fail(err, BSP_ERR_ARGUMENT, 0, "bsp_map_parse: out is NULL");
    memset(out, 0, sizeof *out);
    if (!text && len > 0)
        return bsp_fail(err, BSP_ERR_ARGUMENT, 0, "bsp_map_parse: text is NULL");
    bsp_map_parser ps;
    memset(&ps, 0, sizeof ps);
    ps.p = text;
    ps.end = text ? text + len : text;
    ps.line = 1;
    ps.eof_line = 1;
    for (size_t i = 0; i < len; i++)
        if (text[i] == '\n' && i + 1 < len)
            ps.eof_line++;
    ps.m = out;
    ps.err = err;
    out->num_submodels = 1;
    int st = BSP_OK;
    for (;;) {
        bsp_map_skip(&ps);
        if (ps.p >= ps.end && out->num_entities > 0)
            break;
        if (ps.p >= ps.end || *ps.p != '{') {
            st = bsp_map_expected(&ps, out->num_entities == 0 ? "'{' to start the worldspawn entity"
                                                              : "'{' to start an entity");
            break;
        }
        st = bsp_map_entity_body(&ps);
        if (st)
            break;
    }
    if (st) {
        bsp_map_release(&ps);
        return st;
    }
    for (int i = 0; i < out->num_pairs; i++) {
        out->pairs[i].key = ps.strings + ps.offsets[2 * (size_t)i];
        out->pairs[i].value = ps.strings + ps.offsets[2 * (size_t)i + 1];
    }
    out->strings = ps.strings;
    bsp_mem_free(ps.offsets);
    return BSP_OK;
}

void bsp_map_free(bsp_map *map)
{
    if (!map)
        return;
    bsp_mem_free(map->entities);
    bsp_mem_free(map->brushes);
    bsp_mem_free(map->sides);
    bsp_mem_free(map->pairs);
    bsp_mem_free(map->strings);
    memset(map, 0, sizeof *map);
}

const char *bsp_map_value(const bsp_map *map, const bsp_map_entity *e, const char *key)
{
    if (!map || !e || !key)
        return NULL;
    const char *found = NULL;
    for (int i = e->first_pair; i < e->first_pair + e->num_pairs && i < map->num_pairs; i++)
        if (i >= 0 && strcmp(map->pairs[i].key, key) == 0)
            found = map->pairs[i].value;
    return found;
}
