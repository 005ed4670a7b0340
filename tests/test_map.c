/* The .map reader (src/compile/map.c) and the level generator (tests/support). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "levelgen.h"
#include "map.h"
#include "mathlib.h"
#include "mem.h"
#include "testutil.h"

/* Parses text from a heap copy of exactly its length (no NUL after it), so
 * that the sanitizers catch any read past len. */
static int parse_exact(const char *text, size_t len, bsp_map *m, bsp_error *err)
{
    char *copy = malloc(len ? len : 1);
    assert_non_null(copy);
    memcpy(copy, text, len);
    int st = bsp_map_parse(copy, len, m, err);
    free(copy);
    return st;
}

static int parse_str(const char *text, bsp_map *m, bsp_error *err)
{
    return parse_exact(text, strlen(text), m, err);
}

static void assert_map_empty(const bsp_map *m)
{
    assert_null(m->entities);
    assert_null(m->brushes);
    assert_null(m->sides);
    assert_null(m->pairs);
    assert_null(m->strings);
    assert_int_equal(m->num_entities, 0);
    assert_int_equal(m->num_brushes, 0);
    assert_int_equal(m->num_sides, 0);
    assert_int_equal(m->num_pairs, 0);
}

static void assert_point(const double p[3], double x, double y, double z)
{
    assert_true(p[0] == x);
    assert_true(p[1] == y);
    assert_true(p[2] == z);
}

static const char *const standard_map =
    "// Game: Quake\n"
    "// Format: Standard\n"
    "// entity 0\n"
    "{\n"
    "\"classname\" \"worldspawn\"\n"
    "\"wad\" \"gfx/base.wad\"\n"
    "// brush 0\n"
    "{\n"
    "( 448 -320 64 ) ( 448 -384 64 ) ( 448 -384 0 ) SLIPBOTSD 0 0 90 -1.000000 1.000000\n"
    "( 512 -320 64 ) ( 448 -320 64 ) ( 448 -320 0 ) SLIPBOTSD 0 0 90 -1 1\n"
    "( 512.5 -384.25 64 ) ( 512 -320 64 ) ( 512 -320 0 ) *04water1 16 -8 0 1 1\n"
    "( 448 -384 64 ) ( 512 -384 64 ) ( 512 -384 0 ) +0button 0 0 0 1 1\n"
    "( 448 -384 64 ) ( 448 -320 64 ) ( 512 -320 64 ) {fence 0 0 0 0.5 0.5\n"
    "( 512 -320 48 ) ( 448 -320 48 ) ( 448 -384 48 ) \"quoted tex\" 0 0 0 1 1\n"
    "}\n"
    "}\n"
    "{\n"
    "\"classname\" \"info_player_start\"\n"
    "\"origin\" \"0 0 24\"\n"
    "}\n";

static void test_standard_format(void **state)
{
    (void)state;
    bsp_map m;
    bsp_error err;
    assert_int_equal(parse_str(standard_map, &m, &err), BSP_OK);
    assert_int_equal(err.status, BSP_OK);
    assert_int_equal(m.num_entities, 2);
    assert_int_equal(m.num_brushes, 1);
    assert_int_equal(m.num_sides, 6);
    assert_int_equal(m.num_pairs, 4);
    assert_int_equal(m.num_submodels, 1);
    const bsp_map_entity *w = &m.entities[0];
    assert_int_equal(w->line, 4);
    assert_int_equal(w->submodel, 0);
    assert_int_equal(w->first_brush, 0);
    assert_int_equal(w->num_brushes, 1);
    assert_string_equal(bsp_map_value(&m, w, "wad"), "gfx/base.wad");
    assert_string_equal(bsp_map_value(&m, w, "classname"), "worldspawn");
    assert_null(bsp_map_value(&m, w, "message"));
    assert_null(bsp_map_value(&m, w, "CLASSNAME")); /* keys compare exactly */
    const bsp_map_brush *b = &m.brushes[0];
    assert_int_equal(b->line, 8);
    assert_int_equal(b->entity, 0);
    assert_int_equal(b->first_side, 0);
    assert_int_equal(b->num_sides, 6);
    assert_point(m.sides[0].points[0], 448, -320, 64);
    assert_point(m.sides[0].points[1], 448, -384, 64);
    assert_point(m.sides[0].points[2], 448, -384, 0);
    assert_point(m.sides[2].points[0], 512.5, -384.25, 64);
    const char *tex[6] = {"SLIPBOTSD", "SLIPBOTSD", "*04water1", "+0button", "{fence", "quoted tex"};
    for (int i = 0; i < 6; i++) {
        assert_string_equal(m.sides[i].texture, tex[i]);
        assert_int_equal(m.sides[i].line, 9 + i);
        assert_int_equal(m.sides[i].valve220, 0);
    }
    const bsp_map_entity *p = &m.entities[1];
    assert_int_equal(p->line, 17);
    assert_int_equal(p->submodel, -1);
    assert_int_equal(p->num_brushes, 0);
    assert_string_equal(bsp_map_value(&m, p, "origin"), "0 0 24");
    bsp_map_free(&m);
    assert_map_empty(&m);
}

static void test_valve220_format(void **state)
{
    (void)state;
    const char *text =
        "// Format: Valve\n"
        "{\n"
        "\"mapversion\" \"220\"\n"
        "\"classname\" \"worldspawn\"\n"
        "{\n"
        "( -64 -64 -16 ) ( -64 -63 -16 ) ( -64 -64 -15 ) __TB_empty [ 0 -1 0 0 ] [ 0 0 -1 0 ] 0 1 1\n"
        "( -64 -64 -16 ) ( -64 -64 -15 ) ( -63 -64 -16 ) __TB_empty [ 1 0 0 0 ] [ 0 0 -1 0 ] 0 1 1\n"
        "( -64 -64 -16 ) ( -63 -64 -16 ) ( -64 -63 -16 ) __TB_empty [ -1 0 0 0 ] [ 0 -1 0 0 ] 0 1 1\n"
        "( 64 64 16 ) ( 64 65 16 ) ( 65 64 16 ) __TB_empty [ 1 0 0 0 ] [ 0 -1 0 0 ] 0 1 1\n"
        "( 64 64 16 ) ( 65 64 16 ) ( 64 64 17 ) __TB_empty [ -1 0 0 0 ] [ 0 0 -1 0 ] 0 1 1\n"
        "( 64 64 16 ) ( 64 64 17 ) ( 64 65 16 ) sky1 [ 0.70710678 0.70710678 0 -12.5 ] [ 0 0 -1 3 ] 45 0.25 -2\n"
        "}\n"
        "}";
    bsp_map m;
    bsp_error err;
    assert_int_equal(parse_str(text, &m, &err), BSP_OK);
    assert_int_equal(m.num_sides, 6);
    for (int i = 0; i < 6; i++) {
        assert_int_equal(m.sides[i].valve220, 1);
        assert_int_equal(m.sides[i].line, 6 + i);
    }
    assert_string_equal(m.sides[0].texture, "__TB_empty");
    assert_string_equal(m.sides[5].texture, "sky1");
    assert_point(m.sides[5].points[2], 64, 65, 16);
    assert_string_equal(bsp_map_value(&m, &m.entities[0], "mapversion"), "220");
    bsp_map_free(&m);
}

/* Both side forms in one brush, Quake 2's surface integers after either,
 * and comments between any two tokens. */
static void test_mixed_forms_trailing_fields_and_comments(void **state)
{
    (void)state;
    const char *text =
        "{ // worldspawn\n"
        "\"classname\"//c\n\"worldspawn\" // trailing\n"
        "{//brush\n"
        "( 0 0 0 ) ( 0 1 0 ) ( 0 0 1 ) a 0 0 0 1 1\n"
        "( 0 0 0 ) ( 0 0 1 ) ( 1 0 0 ) b [ 1 0 0 0 ] [ 0 0 -1 0 ] 0 1 1\n"
        "( 0 0 0 ) ( 1 0 0 ) ( 0 1 0 ) e1u1/floor1_3 0 0 0 1 1 0 0 0\n"
        "( 9 9 9 ) ( 9 10 9 ) ( 10 9 9 ) c [ 1 0 0 0 ] [ 0 -1 0 0 ] 0 1 1 8 -16 +300\n"
        "(9 9 9)(10 9 9)(9 9 10) d 0 0 0 1 1//glued\n"
        "( 9 9 9 ) // a comment inside a side\n"
        "( 9 9 10 ) ( 9 10 9 )\n"
        "e 0 0 0 1 1\n"
        "}\n"
        "} // end";
    bsp_map m;
    bsp_error err;
    int st = parse_str(text, &m, &err);
    if (st)
        print_message("%s\n", err.message);
    assert_int_equal(st, BSP_OK);
    assert_int_equal(m.num_sides, 6);
    const int valve[6] = {0, 1, 0, 1, 0, 0};
    const int line[6] = {5, 6, 7, 8, 9, 10};
    const char *tex[6] = {"a", "b", "e1u1/floor1_3", "c", "d", "e"};
    for (int i = 0; i < 6; i++) {
        assert_int_equal(m.sides[i].valve220, valve[i]);
        assert_int_equal(m.sides[i].line, line[i]);
        assert_string_equal(m.sides[i].texture, tex[i]);
    }
    assert_point(m.sides[4].points[1], 10, 9, 9);
    assert_point(m.sides[5].points[2], 9, 10, 9);
    assert_string_equal(bsp_map_value(&m, &m.entities[0], "classname"), "worldspawn");
    assert_int_equal(m.brushes[0].line, 4);
    bsp_map_free(&m);
}

static void test_numbers(void **state)
{
    (void)state;
    const char *text = "{\"classname\" \"worldspawn\"\n{\n"
                       "( -0 +2 .5 ) ( 1. 1e2 -2.5E-1 ) ( 123456789.125 1e-300 7 ) t 0 0 0 1 1\n"
                       "}\n}\n";
    bsp_map m;
    bsp_error err;
    assert_int_equal(parse_str(text, &m, &err), BSP_OK);
    assert_point(m.sides[0].points[0], 0, 2, 0.5);
    assert_point(m.sides[0].points[1], 1, 100, -0.25);
    assert_point(m.sides[0].points[2], 123456789.125, 1e-300, 7);
    bsp_map_free(&m);
}

static void test_decimal(void **state)
{
    (void)state;
    double v = 7;
    assert_int_equal(bsp_map_decimal("-12.5e1", 7, &v), BSP_MAP_NUMBER_OK);
    assert_true(v == -125);
    assert_int_equal(bsp_map_decimal("3.25xyz", 3, &v), BSP_MAP_NUMBER_OK); /* only n bytes */
    assert_true(v == 3.2);
    assert_int_equal(bsp_map_decimal(".5", 2, NULL), BSP_MAP_NUMBER_OK);
    static const char *const bad[] = {"", "+", "-", ".", "e5", "1e", "1e+", "nan", "NaN", "inf",
                                      "-Infinity", "0x1p3", "1,5", "1.2.3", "1 ", " 1", "1f", "--1"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        v = 7;
        assert_int_equal(bsp_map_decimal(bad[i], strlen(bad[i]), &v), BSP_MAP_NUMBER_SYNTAX);
        assert_true(v == 7);
    }
    assert_int_equal(bsp_map_decimal("1e309", 5, &v), BSP_MAP_NUMBER_RANGE);
    assert_int_equal(bsp_map_decimal("-1e309", 6, &v), BSP_MAP_NUMBER_RANGE);
    assert_int_equal(bsp_map_decimal("1e-400", 6, &v), BSP_MAP_NUMBER_OK); /* underflow is 0 */
    assert_true(v == 0);
    char big[300];
    memset(big, '1', sizeof big);
    assert_int_equal(bsp_map_decimal(big, BSP_MAP_NUMBER_MAX, &v), BSP_MAP_NUMBER_OK);
    assert_int_equal(bsp_map_decimal(big, BSP_MAP_NUMBER_MAX + 1, &v), BSP_MAP_NUMBER_LONG);
    assert_int_equal(bsp_map_decimal(NULL, 0, &v), BSP_MAP_NUMBER_SYNTAX);
}

/* bsp_map_decimal agrees with strtod bit for bit on random decimals of
 * every shape (the fast path and the strtod path alike). */
static void test_decimal_matches_strtod(void **state)
{
    (void)state;
    const uint64_t seed = 20240611;
    bsp_test_rng r;
    bsp_test_rng_seed(&r, seed);
    for (int i = 0; i < 200000; i++) {
        char t[96];
        size_t n = 0;
        int sign = bsp_test_rng_int(&r, 0, 2);
        if (sign)
            t[n++] = sign == 1 ? '-' : '+';
        int lead = bsp_test_rng_int(&r, 0, 20), frac = bsp_test_rng_int(&r, -1, 20);
        if (lead == 0 && frac <= 0)
            lead = 1;
        int zeros = bsp_test_rng_int(&r, 0, 3); /* runs of zeros are common in maps */
        for (int k = 0; k < lead; k++)
            t[n++] = (char)(k < zeros ? '0' : '0' + bsp_test_rng_int(&r, 0, 9));
        if (frac >= 0) {
            t[n++] = '.';
            for (int k = 0; k < frac; k++)
                t[n++] = (char)(bsp_test_rng_int(&r, 0, 3) == 0 ? '0' : '0' + bsp_test_rng_int(&r, 0, 9));
        }
        if (bsp_test_rng_int(&r, 0, 3) == 0)
            n += (size_t)snprintf(t + n, sizeof t - n, "e%d", bsp_test_rng_int(&r, -40, 40));
        t[n] = '\0';
        double want = strtod(t, NULL), got = 12345;
        int st = bsp_map_decimal(t, n, &got);
        if (st != BSP_MAP_NUMBER_OK || memcmp(&want, &got, sizeof want) != 0) {
            print_message("seed %llu: '%s' -> %.17g, strtod %.17g\n", (unsigned long long)seed, t, got, want);
            fail();
        }
    }
}

static void test_keys_and_values(void **state)
{
    (void)state;
    const char *text = "{\n"
                       "\"classname\"\t\"worldspawn\"\n"
                       "\"message\" \"a level with spaces, 'quotes' and {braces} // not a comment\"\n"
                       "\"key with spaces\" \"\"\n"
                       "\"\" \"empty key\"\n"
                       "\"sounds\" \"1\"\n"
                       "\"sounds\" \"6\"\n"
                       "}\n";
    bsp_map m;
    bsp_error err;
    assert_int_equal(parse_str(text, &m, &err), BSP_OK);
    const bsp_map_entity *e = &m.entities[0];
    assert_int_equal(e->num_pairs, 6);
    assert_int_equal(e->num_brushes, 0);
    assert_int_equal(e->submodel, 0);
    assert_string_equal(bsp_map_value(&m, e, "message"),
                        "a level with spaces, 'quotes' and {braces} // not a comment");
    assert_string_equal(bsp_map_value(&m, e, "key with spaces"), "");
    assert_string_equal(bsp_map_value(&m, e, ""), "empty key");
    assert_string_equal(bsp_map_value(&m, e, "sounds"), "6"); /* the last one wins */
    assert_string_equal(m.pairs[4].value, "1");
    assert_null(bsp_map_value(&m, e, "wad"));
    assert_null(bsp_map_value(NULL, e, "wad"));
    assert_null(bsp_map_value(&m, NULL, "wad"));
    assert_null(bsp_map_value(&m, e, NULL));
    bsp_map_free(&m);
}

static const char *brush_text(void)
{
    return "{\n( 0 0 0 ) ( 0 1 0 ) ( 0 0 1 ) t 0 0 0 1 1\n}\n";
}

static void test_entity_classification(void **state)
{
    (void)state;
    static const struct {
        const char *classname; /* NULL: no classname key */
        int brushes;
        int submodel;
    } cases[] = {
        {"worldspawn", 1, 0},
        {"func_door", 1, 1},
        {"func_group", 2, 0},
        {"func_detail", 1, 0},
        {"func_detail_wall", 1, 0},
        {"func_detail_fence", 1, 0},
        {"func_illusionary", 1, -1},
        {"func_detail_illusionary", 1, -1},
        {"light", 0, -1},
        {"func_group", 0, -1},
        {"func_wall", 3, 2},
        {"FUNC_GROUP", 1, 0},
        {"Func_Illusionary", 1, -1},
        {NULL, 1, 3},
        {"trigger_once", 1, 4},
        {"func_door", 0, -1},
        {"func_plat", 1, 5},
    };
    const size_t n = sizeof cases / sizeof cases[0];
    char text[8192];
    size_t len = 0;
    for (size_t i = 0; i < n; i++) {
        len += (size_t)snprintf(text + len, sizeof text - len, "{\n");
        if (cases[i].classname)
            len += (size_t)snprintf(text + len, sizeof text - len, "\"classname\" \"%s\"\n",
                                    cases[i].classname);
        for (int b = 0; b < cases[i].brushes; b++)
            len += (size_t)snprintf(text + len, sizeof text - len, "%s", brush_text());
        len += (size_t)snprintf(text + len, sizeof text - len, "}\n");
    }
    assert_true(len < sizeof text);
    bsp_map m;
    bsp_error err;
    assert_int_equal(parse_exact(text, len, &m, &err), BSP_OK);
    assert_int_equal(m.num_entities, (int)n);
    assert_int_equal(m.num_submodels, 6);
    int brushes = 0;
    for (size_t i = 0; i < n; i++) {
        assert_int_equal(m.entities[i].submodel, cases[i].submodel);
        assert_int_equal(m.entities[i].num_brushes, cases[i].brushes);
        assert_int_equal(m.entities[i].first_brush, brushes);
        for (int b = 0; b < cases[i].brushes; b++)
            assert_int_equal(m.brushes[brushes + b].entity, (int)i);
        brushes += cases[i].brushes;
    }
    assert_int_equal(m.num_brushes, brushes);
    bsp_map_free(&m);
}

/* A worldspawn without brushes is still submodel 0, and pairs may follow
 * brushes inside an entity. */
static void test_pairs_after_brushes(void **state)
{
    (void)state;
    const char *text = "{\n\"classname\" \"worldspawn\"\n}\n"
                       "{\n{\n( 0 0 0 ) ( 0 1 0 ) ( 0 0 1 ) t 0 0 0 1 1\n}\n\"classname\" \"func_wall\"\n}\n";
    bsp_map m;
    bsp_error err;
    assert_int_equal(parse_str(text, &m, &err), BSP_OK);
    assert_int_equal(m.entities[0].submodel, 0);
    assert_int_equal(m.entities[0].num_brushes, 0);
    assert_int_equal(m.entities[1].submodel, 1);
    assert_int_equal(m.num_submodels, 2);
    assert_string_equal(bsp_map_value(&m, &m.entities[1], "classname"), "func_wall");
    bsp_map_free(&m);
}

typedef struct error_case {
    const char *text;
    size_t len; /* 0: strlen(text) */
    int line;
    const char *message;
} error_case;

#define WS "{\n\"classname\" \"worldspawn\"\n"
#define SIDE "( 0 0 0 ) ( 0 1 0 ) ( 0 0 1 ) t 0 0 0 1 1\n"

static const error_case error_cases[] = {
    {"", 0, 1, "line 1: expected '{' to start the worldspawn entity, found end of file"},
    {"// only a comment\n\n   \n", 0, 3,
     "line 3: expected '{' to start the worldspawn entity, found end of file"},
    {"\n\nabc {", 0, 3, "line 3: expected '{' to start the worldspawn entity, found 'abc'"},
    {WS "}\n}\n", 0, 4, "line 4: expected '{' to start an entity, found '}'"},
    {WS "}\n\"x\" \"y\"\n", 0, 4, "line 4: expected '{' to start an entity, found '\"x\"'"},
    {WS, 0, 2,
     "line 2: expected a \"key\" \"value\" pair, '{' to start a brush or '}' to end the entity "
     "opened at line 1, found end of file"},
    {WS "classname worldspawn\n}\n", 0, 3,
     "line 3: expected a \"key\" \"value\" pair, '{' to start a brush or '}' to end the entity "
     "opened at line 1, found 'classname'"},
    {"{\n\"classname\"\n}\n", 0, 3, "line 3: expected quoted value after key \"classname\", found '}'"},
    {"{\n\"classname\" worldspawn\n}\n", 0, 2,
     "line 2: expected quoted value after key \"classname\", found 'worldspawn'"},
    {"{\n\"classname\" \"worldspawn\n\"}\n", 0, 2,
     "line 2: expected closing '\"' of quoted value after key \"classname\", found end of line"},
    {"{\n\"classname\" \"worldspawn\"\n\"a\tb\" \"c\td\"\n}\n", 0, 0, NULL}, /* tabs inside strings */
    {"{\n\"classname\" \"world\x01spawn\"\n}\n", 0, 2,
     "line 2: expected closing '\"' of quoted value after key \"classname\", found control "
     "character 0x01"},
    {"{\n\"classname\" \"worldspawn", 0, 2,
     "line 2: expected closing '\"' of quoted value after key \"classname\", found end of file"},
    {"{\n\"class", 0, 2, "line 2: expected closing '\"' of the key, found end of file"},
    {"\x02{", 0, 1,
     "line 1: expected '{' to start the worldspawn entity, found control character 0x02"},
    {WS "{\n" SIDE, 0, 4,
     "line 4: expected '(' to start a side or '}' to end the brush opened at line 3, found end of file"},
    {WS "{\n" SIDE "patchDef2\n}\n}\n", 0, 5,
     "line 5: expected '(' to start a side or '}' to end the brush opened at line 3, found 'patchDef2'"},
    {WS "{\n( 0 0 0 ) 0 1 0 ) ( 0 0 1 ) t 0 0 0 1 1\n}\n}\n", 0, 4,
     "line 4: expected '(' before point 2, found '0'"},
    {WS "{\n( 0 0 0 ) ( 0 1 0 )\n\n( 0 0 1 ) t 0 0 0 1 1\n}\n}\n", 0, 0, NULL},
    {WS "{\n( 0 0 0 ) ( 0 1 0 ) ( 0 0 1\n) t 0 0 0 1 1\n}\n}\n", 0, 0, NULL},
    {WS "{\n( 0 0 0 ) ( 0 1 0 ) [ 0 0 1 ] t 0 0 0 1 1\n}\n}\n", 0, 4,
     "line 4: expected '(' before point 3, found '['"},
    {WS "{\n( 0 0 abc ) ( 0 1 0 ) ( 0 0 1 ) t 0 0 0 1 1\n}\n}\n", 0, 4,
     "line 4: expected number (z of point 1), found 'abc'"},
    {WS "{\n( 0 0 0 abc ) ( 0 1 0 ) ( 0 0 1 ) t 0 0 0 1 1\n}\n}\n", 0, 4,
     "line 4: expected ')' after point, found 'abc'"},
    {WS "{\n( 0 0 0 ( 0 1 0 ) ( 0 0 1 ) t 0 0 0 1 1\n}\n}\n", 0, 4,
     "line 4: expected ')' after point, found '('"},
    {WS "{\n( 0 0 0 ) ( 0 1 ) ( 0 0 1 ) t 0 0 0 1 1\n}\n}\n", 0, 4,
     "line 4: expected number (z of point 2), found ')'"},
    {WS "{\n( 0 0 0 ) ( 0 1 0 ) ( 0 0 1 )\n}\n}\n", 0, 5, "line 5: expected texture name, found '}'"},
    {WS "{\n( 0 0 0 ) ( 0 1 0 ) ( 0 0 1 )", 0, 4, "line 4: expected texture name, found end of file"},
    {WS "{\n( 0 0 0 ) ( 0 1 0 ) ( 0 0 1 ) t\n}\n}\n", 0, 5,
     "line 5: expected number (texture x offset), found '}'"},
    {WS "{\n( 0 0 0 ) ( 0 1 0 ) ( 0 0 1 ) t 0 0 0 1\n}\n}\n", 0, 5,
     "line 5: expected number (texture y scale), found '}'"},
    {WS "{\n( 0 0 0 ) ( 0 1 0 ) ( 0 0 1 ) t 0 0 x 1 1\n}\n}\n", 0, 4,
     "line 4: expected number (texture rotation), found 'x'"},
    {WS "{\n( 0 0 0 ) ( 0 1 0 ) ( 0 0 1 ) t 0 0 0 1 1 1\n}\n}\n", 0, 5,
     "line 5: expected integer (surface flags), found '}'"},
    {WS "{\n( 0 0 0 ) ( 0 1 0 ) ( 0 0 1 ) t 0 0 0 1 1 1 2 3.5\n}\n}\n", 0, 4,
     "line 4: expected integer (surface value), found '3.5'"},
    {WS "{\n( 0 0 0 ) ( 0 1 0 ) ( 0 0 1 ) t 0 0 0 1 1 1 2 3 4\n}\n}\n", 0, 4,
     "line 4: expected '(' to start a side or '}' to end the brush opened at line 3, found '4'"},
    {WS "{\n( 0 0 0 ) ( 0 1 0 ) ( 0 0 1 ) t [ 1 0 0 0 ] 0 0 -1 0 ] 0 1 1\n}\n}\n", 0, 4,
     "line 4: expected '[' before texture axis, found '0'"},
    {WS "{\n( 0 0 0 ) ( 0 1 0 ) ( 0 0 1 ) t [ 1 0 0 ] [ 0 0 -1 0 ] 0 1 1\n}\n}\n", 0, 4,
     "line 4: expected number (texture u offset), found ']'"},
    {WS "{\n( 0 0 0 ) ( 0 1 0 ) ( 0 0 1 ) t [ 1 0 0 0 0 ] [ 0 0 -1 0 ] 0 1 1\n}\n}\n", 0, 4,
     "line 4: expected ']' after texture axis, found '0'"},
    {WS "{\n( 0 0 0 ) ( 0 1 0 ) ( 0 0 1 ) t [ 1 0 0 0 ] [ 0 0 -1 0 ] 0 1\n}\n}\n", 0, 5,
     "line 5: expected number (texture y scale), found '}'"},
    {WS "{\n( 0 0 0 ) ( 0 1 0 ) ( 0 0 1 ) t [ 1 0 0 0 ] [ 0 0 -1 0 ] 1 1\n}\n}\n", 0, 5,
     "line 5: expected number (texture y scale), found '}'"},
    {WS "{\n( 0 0 0 ) ( 0 1 0 ) ( 0 0 1 ) t [ 1 0 0 0 ] [ 0 q -1 0 ] 0 1 1\n}\n}\n", 0, 4,
     "line 4: expected number (texture v axis y), found 'q'"},
    {WS "{\n( nan 0 0 ) ( 0 1 0 ) ( 0 0 1 ) t 0 0 0 1 1\n}\n}\n", 0, 4,
     "line 4: expected number (x of point 1), found 'nan'"},
    {WS "{\n( 0 inf 0 ) ( 0 1 0 ) ( 0 0 1 ) t 0 0 0 1 1\n}\n}\n", 0, 4,
     "line 4: expected number (y of point 1), found 'inf'"},
    {WS "{\n( 0 0 -infinity ) ( 0 1 0 ) ( 0 0 1 ) t 0 0 0 1 1\n}\n}\n", 0, 4,
     "line 4: expected number (z of point 1), found '-infinity'"},
    {WS "{\n( 0 0 0 ) ( 0x10 1 0 ) ( 0 0 1 ) t 0 0 0 1 1\n}\n}\n", 0, 4,
     "line 4: expected number (x of point 2), found '0x10'"},
    {WS "{\n( 0 0 0 ) ( 0 1e999 0 ) ( 0 0 1 ) t 0 0 0 1 1\n}\n}\n", 0, 4,
     "line 4: number (y of point 2) out of range: '1e999'"},
    {WS "{\n( 0 0 0 ) ( 0 1 0 ) ( 0 0 -1e400 ) t 0 0 0 1 1\n}\n}\n", 0, 4,
     "line 4: number (z of point 3) out of range: '-1e400'"},
    {WS "{\n( 0 0 0 ) ( 0 1 0 ) ( 1e 0 1 ) t 0 0 0 1 1\n}\n}\n", 0, 4,
     "line 4: expected number (x of point 3), found '1e'"},
    {WS "{\n( 0 0 0 ) ( 0 1 0 ) ( 1,5 0 1 ) t 0 0 0 1 1\n}\n}\n", 0, 4,
     "line 4: expected number (x of point 3), found '1,5'"},
    {WS "{\n( 0 0 0 ) ( 0 1 0 ) ( --1 0 1 ) t 0 0 0 1 1\n}\n}\n", 0, 4,
     "line 4: expected number (x of point 3), found '--1'"},
    {WS "{\n( 0 0 0 ) ( 0 1 0 ) ( . 0 1 ) t 0 0 0 1 1\n}\n}\n", 0, 4,
     "line 4: expected number (x of point 3), found '.'"},
    {WS "{\n( 0 0 0 ) ( 0 1 0 ) ( 1.2.3 0 1 ) t 0 0 0 1 1\n}\n}\n", 0, 4,
     "line 4: expected number (x of point 3), found '1.2.3'"},
    {WS "{\n( 0 0 0 ) ( 0 1 0 ) ( 0 0 1 ) t 0 0 0 1 1e0x\n}\n}\n", 0, 4,
     "line 4: expected number (texture y scale), found '1e0x'"},
    {WS "{\n( 0 0 0 ) ( 0 1 0 ) ( 0 0 1 ) t 0 0 0 1 1//x\n( 0 0 0 ) ( 0 1 0 ) ( 0 0 1 ) t\x00 0 0 0 1 1\n}\n}\n",
     sizeof(WS "{\n( 0 0 0 ) ( 0 1 0 ) ( 0 0 1 ) t 0 0 0 1 1//x\n( 0 0 0 ) ( 0 1 0 ) ( 0 0 1 ) t\x00 0 0 0 1 1\n}\n}\n") - 1,
     5, "line 5: expected number (texture x offset), found control character 0x00"},
    {WS "{\n( 0 0 0 ) ( 0 1 0 ) ( 0 0 1 ) \"t\n\" 0 0 0 1 1\n}\n}\n", 0, 4,
     "line 4: expected closing '\"' of the texture name, found end of line"},
    {WS "{\n( 0 0 0 ) ( 0 1 0 ) ( 0 0 1 ) "
        "a123456789b123456789c123456789d123456789e123456789f123456789g123 0 0 0 1 1\n}\n}\n",
     0, 4,
     "line 4: texture name longer than 63 characters: 'a123456789b123456789c123...'"},
    {WS "{\n( 0 0 0 ) ( 0 1 0 ) ( 0 0 1 ) "
        "\"a123456789b123456789c123456789d123456789e123456789f123456789g123\" 0 0 0 1 1\n}\n}\n",
     0, 4,
     "line 4: texture name longer than 63 characters: 'a123456789b123456789c123...'"},
    {WS "{\n( 0 0 0 ) ( 0 1 0 ) ( 0 0 1 ) "
        "a123456789b123456789c123456789d123456789e123456789f123456789g12 0 0 0 1 1\n}\n}\n",
     0, 0, NULL},
    {"{\n\"classname\" \"light\"\n}\n", 0, 1,
     "line 1: expected the first entity to be worldspawn, found classname \"light\""},
    {"\n{\n{\n" SIDE "}\n}\n", 0, 2,
     "line 2: expected the first entity to be worldspawn, found no classname"},
    {WS "}\n{\n\"classname\" \"WorldSpawn\"\n}\n", 0, 4,
     "line 4: expected one worldspawn entity, found a second one (the first opens at line 1)"},
    /* the text ends where len says, whatever follows in memory */
    {WS "}\n{ garbage", sizeof(WS "}\n") - 1, 0, NULL},
    {WS "{\n" SIDE "}\n}\n", sizeof(WS "{\n( 0 0 0 ) ( 0 1 0 ) ( 0 0 1 ) t 0 0 0 1") - 1, 4,
     "line 4: expected number (texture y scale), found end of file"},
    {WS "{\n" SIDE "}\n}\n", sizeof(WS "{\n( 0 0 0 ) ( 0 1 0 ) ( 0 0 1 ) t 0 0 0 1 1\n") - 1, 4,
     "line 4: expected '(' to start a side or '}' to end the brush opened at line 3, found end of file"},
    {WS "}", 0, 0, NULL}, /* no trailing newline */
    {WS "}//", 0, 0, NULL},
    {WS "}\n/", 0, 4, "line 4: expected '{' to start an entity, found '/'"},
    /* exponents: signed, and too long for the fast path */
    {WS "{\n( 0 0 0 ) ( 0 1e+0 0 ) ( 0 0 1e-0 ) t 0 0 0 1 1\n}\n}\n", 0, 0, NULL},
    {WS "{\n( 0 0 0 ) ( 0 1 0 ) ( 0 0 1e99999 ) t 0 0 0 1 1\n}\n}\n", 0, 4,
     "line 4: number (z of point 3) out of range: '1e99999'"},
    /* every blank; DEL is a control character */
    {"{\v\f\n\"classname\" \"worldspawn\"\n}\n", 0, 0, NULL},
    {"\x7f{", 0, 1, "line 1: expected '{' to start the worldspawn entity, found control character 0x7f"},
    /* what ends a bare number: a bracket, a brace, a comment (a texture
     * name runs to the next blank, as in qbsp) */
    {WS "{\n( 0] 0 0 ) ( 0 1 0 ) ( 0 0 1 ) t 0 0 0 1 1\n}\n}\n", 0, 4,
     "line 4: expected number (y of point 1), found ']'"},
    {WS "{\n( 0{ 0 0 ) ( 0 1 0 ) ( 0 0 1 ) t 0 0 0 1 1\n}\n}\n", 0, 4,
     "line 4: expected number (y of point 1), found '{'"},
    {WS "{\n( 0 0 0//c\n) ( 0 1 0 ) ( 0 0 1 ) t 0 0 0 1 1\n}\n}\n", 0, 0, NULL},
    {WS "{\n( abc//c\n0 0 ) ( 0 1 0 ) ( 0 0 1 ) t 0 0 0 1 1\n}\n}\n", 0, 4,
     "line 4: expected number (x of point 1), found 'abc'"},
    /* Quake 2 surface fields start with a sign too, never a point */
    {WS "{\n( 0 0 0 ) ( 0 1 0 ) ( 0 0 1 ) t 0 0 0 1 1 +1 -2 3\n}\n}\n", 0, 0, NULL},
    {WS "{\n( 0 0 0 ) ( 0 1 0 ) ( 0 0 1 ) t 0 0 0 1 1 .5 2 3\n}\n}\n", 0, 4,
     "line 4: expected integer (surface contents), found '.5'"},
    /* long and quoted offending tokens as quoted in the message */
    {WS "{\n( abcdefghijklmnopqrstuvwxyz 0 0 ) ( 0 1 0 ) ( 0 0 1 ) t 0 0 0 1 1\n}\n}\n", 0, 4,
     "line 4: expected number (x of point 1), found 'abcdefghijklmnopqrstuvwx...'"},
    {WS "{\n( \"q\" 0 0 ) ( 0 1 0 ) ( 0 0 1 ) t 0 0 0 1 1\n}\n}\n", 0, 4,
     "line 4: expected number (x of point 1), found '\"q\"'"},
    /* vertical tab and form feed are white space */
    {"{\v\"classname\"\f\"worldspawn\"\n}\n", 0, 0, NULL},
    {WS "}\n/", 0, 4, "line 4: expected '{' to start an entity, found '/'"}, /* a '/' that is no comment */
    {"{\n\"cla\x02ss\" \"x\"\n}\n", 0, 2, "line 2: expected closing '\"' of the key, found control character 0x02"},
    {"{\n\"class\nname\" \"x\"\n}\n", 0, 2, "line 2: expected closing '\"' of the key, found end of line"},
    {WS "{\n( 1e999 0 0 ) ( 0 1 0 ) ( 0 0 1 ) t 0 0 0 1 1\n}\n}\n", 0, 4,
     "line 4: number (x of point 1) out of range: '1e999'"},
    {WS "{\n( 1.000000000000000000000000000000e999 0 0 ) ( 0 1 0 ) ( 0 0 1 ) t 0 0 0 1 1\n}\n}\n", 0, 4,
     "line 4: number (x of point 1) out of range: '1.0000000000000000000000'"},
    {WS "{\n( 0 0 0 ) ( 0 1 0 ) ( 0 0 1 ) t", 0, 4, "line 4: expected number (texture x offset), found end of file"},
    {WS "{\n( 0 0 0 ) ( 0 1 0 ) ( 0 0 1 ) t 0 0 0 1 1 +1 2 3\n}\n}\n", 0, 0, NULL}, /* Quake 2's fields, signed */
    {"{\n\"abcdefghijklmnopqrstuvwxyz0123\"\n}\n", 0, 3,
     "line 3: expected quoted value after key \"abcdefghijklmnopqrstuvwx...\", found '}'"},
};

static void test_error_paths(void **state)
{
    (void)state;
    for (size_t i = 0; i < sizeof error_cases / sizeof error_cases[0]; i++) {
        const error_case *c = &error_cases[i];
        size_t len = c->len ? c->len : strlen(c->text);
        bsp_map m;
        bsp_error err;
        int st = parse_exact(c->text, len, &m, &err);
        int want = c->message ? BSP_ERR_PARSE : BSP_OK;
        if (st != want || (c->message && (err.line != c->line || strcmp(err.message, c->message) != 0)))
            print_message("case %zu: status %s line %d message \"%s\"\n", i, bsp_status_name(st), err.line,
                          err.message);
        assert_int_equal(st, want);
        assert_int_equal(err.status, want);
        if (c->message) {
            assert_int_equal(err.line, c->line);
            assert_string_equal(err.message, c->message);
            assert_map_empty(&m);
        } else {
            assert_int_equal(err.line, 0);
            bsp_map_free(&m);
        }
    }
}

static void test_arguments(void **state)
{
    (void)state;
    bsp_map m;
    bsp_error err;
    assert_int_equal(bsp_map_parse("{}", 2, NULL, &err), BSP_ERR_ARGUMENT);
    assert_int_equal(err.status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_map_parse(NULL, 5, &m, &err), BSP_ERR_ARGUMENT);
    assert_map_empty(&m);
    assert_int_equal(bsp_map_parse(NULL, 0, &m, &err), BSP_ERR_PARSE);
    assert_int_equal(err.line, 1);
    assert_int_equal(bsp_map_parse(WS "}", 2, &m, NULL), BSP_ERR_PARSE); /* err may be NULL */
    assert_int_equal(bsp_map_parse(WS "}", strlen(WS "}"), &m, NULL), BSP_OK);
    bsp_map_free(&m);
    bsp_map_free(&m); /* freeing an emptied map is harmless */
    bsp_map_free(NULL);
}

/* A brush may have up to BSP_MAX_BRUSH_SIDES sides and no more. */
static void test_side_limit(void **state)
{
    (void)state;
    const char *side = "(0 0 0)(0 1 0)(0 0 1)t 0 0 0 1 1\n";
    size_t sl = strlen(side);
    size_t n = BSP_MAX_BRUSH_SIDES + 1;
    size_t cap = strlen(WS "{\n") + n * sl + 16;
    char *text = malloc(cap);
    assert_non_null(text);
    size_t len = (size_t)snprintf(text, cap, WS "{\n");
    for (size_t i = 0; i < n; i++) {
        memcpy(text + len, side, sl);
        len += sl;
    }
    memcpy(text + len, "}\n}\n", 4);
    len += 4;
    bsp_map m;
    bsp_error err;
    assert_int_equal(bsp_map_parse(text, len, &m, &err), BSP_ERR_PARSE);
    int line = 4 + BSP_MAX_BRUSH_SIDES;
    char want[256];
    snprintf(want, sizeof want, "line %d: brush opened at line 3 has more than %d sides", line,
             BSP_MAX_BRUSH_SIDES);
    assert_int_equal(err.line, line);
    assert_string_equal(err.message, want);
    /* drop one side: exactly at the limit is accepted */
    size_t cut = strlen(WS "{\n") + (n - 1) * sl;
    memmove(text + cut, text + cut + sl, len - cut - sl);
    len -= sl;
    assert_int_equal(bsp_map_parse(text, len, &m, &err), BSP_OK);
    assert_int_equal(m.num_sides, BSP_MAX_BRUSH_SIDES);
    assert_int_equal(m.brushes[0].num_sides, BSP_MAX_BRUSH_SIDES);
    bsp_map_free(&m);
    free(text);
}

static void test_long_number(void **state)
{
    (void)state;
    char text[1024];
    int n = snprintf(text, sizeof text, WS "{\n( 0 0 0.");
    for (int i = 0; i < 300; i++)
        text[n++] = '0';
    n += snprintf(text + n, sizeof text - (size_t)n, "1 ) ( 0 1 0 ) ( 0 0 1 ) t 0 0 0 1 1\n}\n}\n");
    bsp_map m;
    bsp_error err;
    assert_int_equal(parse_exact(text, (size_t)n, &m, &err), BSP_ERR_PARSE);
    assert_int_equal(err.line, 4);
    assert_string_equal(err.message, "line 4: number (z of point 1) longer than 256 characters");
}

/* Every allocation the parse makes may fail: the result is NOMEM with
 * nothing left allocated, until enough succeed. */
static void test_allocation_failure(void **state)
{
    (void)state;
    size_t len;
    char *text = bsp_test_read_file("data/door.map", &len);
    assert_non_null(text);
    bsp_test_counter_reset();
    bsp_test_counter_install();
    int failures = 0;
    for (long n = 0;; n++) {
        bsp_test_counter_reset();
        bsp_test_counter_fail_after(n);
        bsp_map m;
        bsp_error err;
        int st = bsp_map_parse(text, len, &m, &err);
        if (st == BSP_OK) {
            assert_true(bsp_test_counter_live_bytes() > 0);
            assert_int_equal(m.num_brushes, 11);
            bsp_map_free(&m);
            assert_int_equal(bsp_test_counter_live_bytes(), 0);
            assert_int_equal(bsp_test_counter_live_blocks(), 0);
            break;
        }
        assert_int_equal(st, BSP_ERR_NOMEM);
        assert_int_equal(err.status, BSP_ERR_NOMEM);
        assert_int_equal(err.line, 0);
        assert_non_null(strstr(err.message, "out of memory"));
        assert_map_empty(&m);
        assert_int_equal(bsp_test_counter_live_bytes(), 0);
        assert_int_equal(bsp_test_counter_live_blocks(), 0);
        failures++;
        assert_true(n < 1000);
    }
    assert_true(failures >= 5); /* entities, brushes, sides, pairs, strings at least */
    bsp_test_counter_reset();
    bsp_set_allocator(NULL);
    free(text);
}

/* ---- geometry helpers for checking side orientation ---------------------- */

typedef struct test_plane {
    double n[3], d;
} test_plane;

/* id qbsp's plane from a side's three points. */
static test_plane side_plane(const bsp_map_side *s)
{
    double a[3], b[3];
    test_plane p;
    bsp_sub3(s->points[0], s->points[1], a);
    bsp_sub3(s->points[2], s->points[1], b);
    bsp_cross3(a, b, p.n);
    bsp_normalize3(p.n);
    p.d = bsp_dot3(p.n, s->points[1]);
    return p;
}

#define MAX_TEST_SIDES 64
#define MAX_TEST_VERTS 512

/* Corners of the brush: intersections of three planes behind all others. */
static int brush_vertices(const test_plane *p, int n, double v[][3], double eps)
{
    int nv = 0;
    for (int i = 0; i < n; i++)
        for (int j = i + 1; j < n; j++)
            for (int k = j + 1; k < n; k++) {
                double c12[3], c20[3], c01[3];
                bsp_cross3(p[j].n, p[k].n, c12);
                bsp_cross3(p[k].n, p[i].n, c20);
                bsp_cross3(p[i].n, p[j].n, c01);
                double det = bsp_dot3(p[i].n, c12);
                if (fabs(det) < 1e-9)
                    continue;
                double x[3];
                for (int a = 0; a < 3; a++)
                    x[a] = (p[i].d * c12[a] + p[j].d * c20[a] + p[k].d * c01[a]) / det;
                int inside = 1;
                for (int m = 0; m < n && inside; m++)
                    inside = bsp_dot3(p[m].n, x) - p[m].d <= eps;
                if (inside && nv < MAX_TEST_VERTS)
                    memcpy(v[nv++], x, sizeof v[0]);
            }
    return nv;
}

/* The brush's centre (mean of its corners) lies behind every side plane by
 * more than margin; with faces set, each side also holds >= 3 corners. */
static int brush_is_outward(const bsp_map *m, const bsp_map_brush *b, double margin, int faces)
{
    test_plane p[MAX_TEST_SIDES];
    static double v[MAX_TEST_VERTS][3];
    if (b->num_sides > MAX_TEST_SIDES)
        return 0;
    for (int i = 0; i < b->num_sides; i++)
        p[i] = side_plane(&m->sides[b->first_side + i]);
    int nv = brush_vertices(p, b->num_sides, v, 1e-6);
    if (nv < 4)
        return 0;
    double c[3] = {0, 0, 0};
    for (int i = 0; i < nv; i++)
        for (int a = 0; a < 3; a++)
            c[a] += v[i][a] / nv;
    for (int i = 0; i < b->num_sides; i++) {
        if (bsp_dot3(p[i].n, c) - p[i].d > -margin)
            return 0;
        if (faces) {
            int on = 0;
            for (int k = 0; k < nv; k++)
                on += fabs(bsp_dot3(p[i].n, v[k]) - p[i].d) < 1e-6;
            if (on < 3)
                return 0;
        }
    }
    return 1;
}

/* E1M1 is id's own data: its counts, its first side, and the point order
 * convention (normal = cross(p0 - p1, p2 - p1) points out of every brush). */
static void test_e1m1(void **state)
{
    (void)state;
    size_t len;
    char *text = bsp_test_read_file("data/e1m1.map", &len);
    assert_non_null(text);
    assert_int_equal(len, 673596);
    bsp_map m;
    bsp_error err;
    assert_int_equal(bsp_map_parse(text, len, &m, &err), BSP_OK);
    assert_int_equal(m.num_entities, 370);
    assert_int_equal(m.num_brushes, 1257);
    assert_int_equal(m.num_sides, 7523);
    assert_int_equal(m.num_pairs, 1162);
    assert_int_equal(m.num_submodels, 58);
    const bsp_map_entity *w = &m.entities[0];
    assert_int_equal(w->submodel, 0);
    assert_int_equal(w->num_brushes, 1163);
    assert_string_equal(bsp_map_value(&m, w, "message"), "the Slipgate Complex");
    assert_string_equal(bsp_map_value(&m, w, "worldtype"), "2");
    int with_brushes = 0, last_sub = 0;
    for (int i = 1; i < m.num_entities; i++) {
        const bsp_map_entity *e = &m.entities[i];
        if (e->num_brushes > 0) {
            with_brushes++;
            assert_int_equal(e->submodel, last_sub + 1);
            last_sub = e->submodel;
        } else {
            assert_int_equal(e->submodel, -1);
        }
    }
    assert_int_equal(with_brushes, 57);
    const bsp_map_side *s = &m.sides[0];
    assert_point(s->points[0], 448, -320, 64);
    assert_point(s->points[1], 448, -384, 64);
    assert_point(s->points[2], 448, -384, 0);
    assert_string_equal(s->texture, "SLIPBOTSD");
    assert_int_equal(s->line, 8);
    assert_int_equal(m.brushes[0].line, 7);
    assert_string_equal(m.sides[4].texture, "+0SLIPBOT");
    /* the x = 448 face of a brush spanning x 448..512 faces -x */
    test_plane p = side_plane(s);
    assert_true(p.n[0] == -1 && p.n[1] == 0 && p.n[2] == 0);
    assert_true(p.d == -448);
    int outward = 0;
    for (int i = 0; i < m.num_brushes; i++)
        outward += brush_is_outward(&m, &m.brushes[i], 1e-3, 0);
    assert_int_equal(outward, m.num_brushes);
    bsp_map_free(&m);
    free(text);
}

static void test_data_levels(void **state)
{
    (void)state;
    static const struct {
        const char *path;
        int entities, brushes, sides, submodels, valve_sides;
    } levels[] = {
        {"data/room.map", 3, 10, 60, 1, 0},     {"data/stairs.map", 3, 15, 90, 1, 0},
        {"data/ramps.map", 3, 9, 51, 1, 0},     {"data/thinwall.map", 4, 7, 42, 1, 0},
        {"data/rotated.map", 3, 8, 48, 1, 0},   {"data/water.map", 3, 15, 90, 1, 0},
        {"data/clip.map", 3, 7, 42, 1, 0},      {"data/door.map", 6, 11, 66, 2, 0},
        {"data/valve.map", 3, 7, 42, 1, 42},
    };
    for (size_t i = 0; i < sizeof levels / sizeof levels[0]; i++) {
        size_t len;
        char *text = bsp_test_read_file(levels[i].path, &len);
        assert_non_null(text);
        bsp_map m;
        bsp_error err;
        int st = bsp_map_parse(text, len, &m, &err);
        if (st)
            print_message("%s: %s\n", levels[i].path, err.message);
        assert_int_equal(st, BSP_OK);
        assert_int_equal(m.num_entities, levels[i].entities);
        assert_int_equal(m.num_brushes, levels[i].brushes);
        assert_int_equal(m.num_sides, levels[i].sides);
        assert_int_equal(m.num_submodels, levels[i].submodels);
        int valve = 0;
        for (int k = 0; k < m.num_sides; k++)
            valve += m.sides[k].valve220;
        assert_int_equal(valve, levels[i].valve_sides);
        for (int k = 0; k < m.num_brushes; k++) {
            if (!brush_is_outward(&m, &m.brushes[k], 0.25, 1))
                print_message("%s: brush at line %d\n", levels[i].path, m.brushes[k].line);
            assert_true(brush_is_outward(&m, &m.brushes[k], 0.25, 1));
        }
        bsp_map_free(&m);
        free(text);
    }
}

static int count_texture(const bsp_map *m, const char *tex)
{
    int n = 0;
    for (int i = 0; i < m->num_brushes; i++)
        n += strcmp(m->sides[m->brushes[i].first_side].texture, tex) == 0;
    return n;
}

static void test_data_level_contents(void **state)
{
    (void)state;
    size_t len;
    bsp_map m;
    bsp_error err;
    char *text = bsp_test_read_file("data/water.map", &len);
    assert_non_null(text);
    assert_int_equal(bsp_map_parse(text, len, &m, &err), BSP_OK);
    assert_int_equal(count_texture(&m, "*04water1"), 1);
    assert_int_equal(count_texture(&m, "*slime0"), 1);
    assert_int_equal(count_texture(&m, "*lava1"), 1);
    assert_int_equal(count_texture(&m, "sky1"), 1);
    bsp_map_free(&m);
    free(text);

    text = bsp_test_read_file("data/clip.map", &len);
    assert_non_null(text);
    assert_int_equal(bsp_map_parse(text, len, &m, &err), BSP_OK);
    assert_int_equal(count_texture(&m, "clip"), 1);
    bsp_map_free(&m);
    free(text);

    text = bsp_test_read_file("data/door.map", &len);
    assert_non_null(text);
    assert_int_equal(bsp_map_parse(text, len, &m, &err), BSP_OK);
    int door = -1, illusionary = -1;
    for (int i = 0; i < m.num_entities; i++) {
        const char *cls = bsp_map_value(&m, &m.entities[i], "classname");
        if (strcmp(cls, "func_door") == 0)
            door = i;
        if (strcmp(cls, "func_illusionary") == 0)
            illusionary = i;
    }
    assert_true(door > 0 && illusionary > 0);
    assert_int_equal(m.entities[door].submodel, 1);
    assert_int_equal(m.entities[door].num_brushes, 1);
    assert_int_equal(m.entities[illusionary].submodel, -1);
    assert_int_equal(m.entities[illusionary].num_brushes, 1);
    bsp_map_free(&m);
    free(text);
}

/* ---- the level generator ------------------------------------------------------ */

static void check_generated(uint64_t seed, const bsp_levelgen_options *o)
{
    size_t len;
    char *text = bsp_levelgen(seed, o, &len);
    assert_non_null(text);
    assert_int_equal(strlen(text), len);
    bsp_map m;
    bsp_error err;
    int st = bsp_map_parse(text, len, &m, &err);
    if (st)
        print_message("levelgen seed %llu: %s\n", (unsigned long long)seed, err.message);
    assert_int_equal(st, BSP_OK);
    assert_int_equal(m.num_entities, 1 + o->num_entities);
    assert_int_equal(m.num_submodels, 1 + o->num_entities);
    assert_int_equal(m.entities[0].num_brushes, o->num_brushes);
    for (int e = 1; e < m.num_entities; e++) {
        assert_string_equal(bsp_map_value(&m, &m.entities[e], "classname"), "func_door");
        assert_int_equal(m.entities[e].submodel, e);
        assert_in_range(m.entities[e].num_brushes, 1, 3);
    }
    int valve = 0, rotated = 0;
    for (int i = 0; i < m.num_brushes; i++) {
        const bsp_map_brush *b = &m.brushes[i];
        assert_in_range(b->num_sides, 6, 9);
        if (!brush_is_outward(&m, b, 1e-3, 1)) {
            print_message("levelgen seed %llu: brush %d at line %d is not outward/convex\n",
                          (unsigned long long)seed, i, b->line);
            fail();
        }
        for (int k = 0; k < b->num_sides; k++) {
            const bsp_map_side *s = &m.sides[b->first_side + k];
            valve += s->valve220;
            assert_string_equal(s->texture, m.sides[b->first_side].texture);
            for (int a = 0; a < 3; a++)
                for (int c = 0; c < 3; c++)
                    assert_true(fabs(s->points[a][c]) <= o->extent + 200);
            test_plane p = side_plane(s);
            int axial = fabs(p.n[0]) == 1 || fabs(p.n[1]) == 1 || fabs(p.n[2]) == 1;
            rotated += !axial;
        }
    }
    if (o->valve220_fraction == 1)
        assert_int_equal(valve, m.num_sides);
    if (o->valve220_fraction == 0)
        assert_int_equal(valve, 0);
    if (o->rotated_fraction == 0 && o->slanted_fraction == 0)
        assert_int_equal(rotated, 0);
    if (o->rotated_fraction == 1)
        assert_true(rotated > 0);
    bsp_map_free(&m);
    free(text);
}

static void test_levelgen_parses_and_is_outward(void **state)
{
    (void)state;
    bsp_levelgen_options o = bsp_levelgen_defaults();
    assert_int_equal(o.num_brushes, 200);
    assert_int_equal(o.num_entities, 2);
    assert_int_equal(o.grid, 16);
    for (uint64_t seed = 1; seed <= 4; seed++)
        check_generated(seed, &o);
    bsp_levelgen_options all = o;
    all.num_brushes = 150;
    all.rotated_fraction = 1;
    all.slanted_fraction = 1;
    all.valve220_fraction = 1;
    all.num_entities = 5;
    check_generated(77, &all);
    bsp_levelgen_options axial = o;
    axial.rotated_fraction = 0;
    axial.slanted_fraction = 0;
    axial.valve220_fraction = 0;
    axial.num_entities = 0;
    axial.grid = 0;
    axial.extent = 100;
    axial.min_size = 0.5;
    axial.max_size = 4;
    check_generated(5, &axial);
    bsp_levelgen_options small = o;
    small.min_size = 1;
    small.max_size = 3;
    small.slanted_fraction = 1;
    small.num_brushes = 100;
    check_generated(6, &small);
}

static void test_levelgen_is_deterministic(void **state)
{
    (void)state;
    bsp_levelgen_options o = bsp_levelgen_defaults();
    size_t la, lb, lc;
    char *a = bsp_levelgen(42, &o, &la);
    char *b = bsp_levelgen(42, NULL, &lb);
    char *c = bsp_levelgen(43, &o, &lc);
    assert_non_null(a);
    assert_non_null(b);
    assert_non_null(c);
    assert_int_equal(la, lb);
    assert_memory_equal(a, b, la);
    assert_true(la != lc || memcmp(a, c, la) != 0);
    bsp_levelgen_options none = o;
    none.num_brushes = 0;
    none.num_entities = 0;
    char *d = bsp_levelgen(1, &none, NULL);
    assert_non_null(d);
    bsp_map m;
    bsp_error err;
    assert_int_equal(bsp_map_parse(d, strlen(d), &m, &err), BSP_OK);
    assert_int_equal(m.num_entities, 1);
    assert_int_equal(m.num_brushes, 0);
    bsp_map_free(&m);
    free(a);
    free(b);
    free(c);
    free(d);
}

/* Fractions steer the textures: liquids, clip and sky appear in about
 * their share, only in the world. */
static void test_levelgen_textures(void **state)
{
    (void)state;
    bsp_levelgen_options o = bsp_levelgen_defaults();
    o.num_brushes = 1000;
    o.liquid_fraction = 0.2;
    o.clip_fraction = 0.1;
    o.sky_fraction = 0.1;
    size_t len;
    char *text = bsp_levelgen(9, &o, &len);
    assert_non_null(text);
    bsp_map m;
    bsp_error err;
    assert_int_equal(bsp_map_parse(text, len, &m, &err), BSP_OK);
    int liquid = 0, clip = 0, sky = 0;
    for (int i = 0; i < m.entities[0].num_brushes; i++) {
        const char *t = m.sides[m.brushes[i].first_side].texture;
        liquid += t[0] == '*';
        clip += strcmp(t, "clip") == 0;
        sky += strcmp(t, "sky1") == 0;
    }
    assert_in_range(liquid, 150, 250);
    assert_in_range(clip, 60, 140);
    assert_in_range(sky, 60, 140);
    for (int i = m.entities[0].num_brushes; i < m.num_brushes; i++) {
        const char *t = m.sides[m.brushes[i].first_side].texture;
        assert_true(t[0] != '*' && strcmp(t, "clip") != 0 && strcmp(t, "sky1") != 0);
    }
    bsp_map_free(&m);
    free(text);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_standard_format),
        cmocka_unit_test(test_valve220_format),
        cmocka_unit_test(test_mixed_forms_trailing_fields_and_comments),
        cmocka_unit_test(test_numbers),
        cmocka_unit_test(test_decimal),
        cmocka_unit_test(test_decimal_matches_strtod),
        cmocka_unit_test(test_keys_and_values),
        cmocka_unit_test(test_entity_classification),
        cmocka_unit_test(test_pairs_after_brushes),
        cmocka_unit_test(test_error_paths),
        cmocka_unit_test(test_arguments),
        cmocka_unit_test(test_side_limit),
        cmocka_unit_test(test_long_number),
        cmocka_unit_test(test_allocation_failure),
        cmocka_unit_test(test_e1m1),
        cmocka_unit_test(test_data_levels),
        cmocka_unit_test(test_data_level_contents),
        cmocka_unit_test(test_levelgen_parses_and_is_outward),
        cmocka_unit_test(test_levelgen_is_deterministic),
        cmocka_unit_test(test_levelgen_textures),
    };
    return cmocka_run_group_tests_name("map", tests, NULL, NULL);
}
