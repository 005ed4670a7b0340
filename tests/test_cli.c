/* The bsphull tool (src/tool/cli.c), run as a program: exact outputs and exit
 * statuses for good and bad lines, bad arguments and bad files. The tool is
 * found next to this test's build directory (../bsphull from
 * BUILD/tests/test_cli), so the sanitizer build tests the sanitizer tool. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "brute.h"
#include "bsphull_compile.h"
#include "model.h"
#include "testutil.h"

static char tool[4096]; /* path of the bsphull binary */
static char tmpdir[256];

static void temp_path(char *out, size_t size, const char *name)
{
    snprintf(out, size, "%s/%s", tmpdir, name);
}

static char *read_all(const char *path)
{
    size_t len;
    char *s = bsp_test_read_file(path, &len);
    assert_non_null(s);
    return s;
}

/* Runs `bsphull ARGS < input > out 2> err`; returns the exit status. */
static int run(const char *args, const char *input, char **out, char **err)
{
    char in_path[512], out_path[512], err_path[512], cmd[8192];
    temp_path(in_path, sizeof in_path, "stdin.txt");
    temp_path(out_path, sizeof out_path, "stdout.txt");
    temp_path(err_path, sizeof err_path, "stderr.txt");
    FILE *f = fopen(in_path, "wb");
    assert_non_null(f);
    if (input)
        fputs(input, f);
    fclose(f);
    snprintf(cmd, sizeof cmd, "%s %s < %s > %s 2> %s", tool, args, in_path, out_path, err_path);
    int st = system(cmd);
    assert_true(st != -1 && WIFEXITED(st));
    char *o = read_all(out_path), *e = read_all(err_path);
    if (out)
        *out = o;
    else
        free(o);
    if (err)
        *err = e;
    else
        free(e);
    return WEXITSTATUS(st);
}

/* A model by hand: point hull "z >= 0 and x < 100 is empty, else solid"
 * and a box hull "z >= 24 empty"; a second submodel with a single-leaf
 * hull pair. */
static void write_small_model(const char *path)
{
    bsp_dplane planes[3] = {{{0, 0, 1}, 0}, {{1, 0, 0}, 100}, {{0, 0, 1}, 24}};
    bsp_cnode n0[2] = {{0, {1, BSP_CONTENTS_SOLID}}, {1, {BSP_CONTENTS_SOLID, BSP_CONTENTS_EMPTY}}};
    bsp_cnode n1[1] = {{2, {BSP_CONTENTS_EMPTY, BSP_CONTENTS_SOLID}}};
    bsp_build_hull hulls[4] = {
        {n0, 2, 0, {0, 0, 0}, {0, 0, 0}},
        {n1, 1, 0, {-16, -16, -24}, {16, 16, 32}},
        {NULL, 0, BSP_CONTENTS_WATER, {0, 0, 0}, {0, 0, 0}},
        {NULL, 0, BSP_CONTENTS_EMPTY, {-16, -16, -24}, {16, 16, 32}},
    };
    bsp_submodel subs[2] = {{{-1, -2, -3}, {1, 2, 3.5f}, {0, 0, 0}, 0}, {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}, 0}};
    bsp_build_input in = {planes, 3, 2, 2, hulls, subs, 0, NULL, 0, NULL, 0};
    bsp_error err;
    bsp_model *m = bsp_model_build(&in, &err);
    assert_non_null(m);
    assert_int_equal(bsp_model_save(m, path, &err), BSP_OK);
    bsp_model_free(m);
}

static void test_usage(void **state)
{
    (void)state;
    char *out, *err;
    assert_int_equal(run("", NULL, &out, &err), 2);
    assert_string_equal(out, "");
    assert_non_null(strstr(err, "bsphull: missing command\nusage:"));
    free(out);
    free(err);
    assert_int_equal(run("frobnicate", NULL, &out, &err), 2);
    assert_non_null(strstr(err, "bsphull: unknown command 'frobnicate'"));
    free(out);
    free(err);
    assert_int_equal(run("--help", NULL, &out, &err), 0);
    assert_non_null(strstr(out, "bsphull compile IN.map -o OUT.bsph"));
    free(out);
    free(err);
    assert_int_equal(run("--version", NULL, &out, NULL), 0);
    assert_string_equal(out, "bsphull " BSP_VERSION_STRING "\n");
    free(out);
}

static void test_info(void **state)
{
    (void)state;
    char path[512], args[1024];
    temp_path(path, sizeof path, "small.bsph");
    write_small_model(path);
    snprintf(args, sizeof args, "info %s", path);
    char *out, *err;
    assert_int_equal(run(args, NULL, &out, &err), 0);
    /* the model's own size is model.c's business: take it from the library */
    bsp_error e;
    bsp_model *m = bsp_model_load(path, &e);
    assert_non_null(m);
    size_t bytes = bsp_model_get_info(m).bytes;
    bsp_model_free(m);
    char want[2048];
    snprintf(want, sizeof want,
             "file %s\n"
             "bytes %zu\n"
             "submodels 2\n"
             "hulls 2\n"
             "planes 3\n"
             "nodes 3\n"
             "dropped_brushes 0\n"
             "mixed_contents_brushes 0\n"
             "entities 0\n"
             "faces 0\n"
             "brushes 0\n"
             "submodel 0 bounds -1,-2,-3:1,2,3.5\n"
             "submodel 0 hull 0 box 0,0,0:0,0,0 root 0 nodes 2 planes 2 depth 2 bytes 58\n"
             "submodel 0 hull 1 box -16,-16,-24:16,16,32 root 2 nodes 1 planes 1 depth 1 bytes 29\n"
             "submodel 1 bounds 0,0,0:0,0,0\n"
             "submodel 1 hull 0 box 0,0,0:0,0,0 root -3 nodes 0 planes 0 depth 0 bytes 0\n"
             "submodel 1 hull 1 box -16,-16,-24:16,16,32 root -1 nodes 0 planes 0 depth 0 bytes 0\n",
             path, bytes);
    assert_string_equal(out, want);
    assert_string_equal(err, "");
    free(out);
    free(err);
    assert_int_equal(run("info", NULL, NULL, &err), 2);
    assert_non_null(strstr(err, "info: needs exactly one .bsph file"));
    free(err);
}

static void test_contents_lines(void **state)
{
    (void)state;
    char path[512], args[1024];
    temp_path(path, sizeof path, "small.bsph");
    write_small_model(path);
    snprintf(args, sizeof args, "contents %s", path);
    char *out, *err;
    const char *input = "0 0 64\n"
                        "0 0 -100\n"
                        "200 0 5\n"
                        "1 2\n"
                        "\n"
                        "1 2 nan\n"
                        "1 2 1e39\n"
                        "  99.5\t0 0 \r\n"
                        "abc 1 2\n"
                        "0x1 0 0\n"
                        "1 2 3 4\n"
                        "100 0 0\n"
                        "1e2 -0 1e-3"; /* no newline at the end */
    assert_int_equal(run(args, input, &out, &err), 1);
    assert_string_equal(out, "-1\n-2\n-2\n-1\n-2\n-2\n");
    assert_string_equal(err, "bsphull: line 4: expected 3 numbers \"x y z\", found 2\n"
                             "bsphull: line 5: expected 3 numbers \"x y z\", found 0\n"
                             "bsphull: line 6: bad number 'nan' (x y z)\n"
                             "bsphull: line 7: number out of float range '1e39' (x y z)\n"
                             "bsphull: line 9: bad number 'abc' (x y z)\n"
                             "bsphull: line 10: bad number '0x1' (x y z)\n"
                             "bsphull: line 11: expected 3 numbers \"x y z\", found 4\n");
    free(out);
    free(err);

    /* all good: exit 0; hull and submodel selection */
    assert_int_equal(run(args, "0 0 1\n", &out, &err), 0);
    assert_string_equal(out, "-1\n");
    assert_string_equal(err, "");
    free(out);
    free(err);
    snprintf(args, sizeof args, "contents %s --hull 1", path);
    assert_int_equal(run(args, "0 0 23.9\n0 0 24\n", &out, &err), 0);
    assert_string_equal(out, "-2\n-1\n");
    free(out);
    free(err);
    snprintf(args, sizeof args, "contents --submodel 1 %s --hull 0", path);
    assert_int_equal(run(args, "5 5 5\n", &out, &err), 0);
    assert_string_equal(out, "-3\n");
    free(out);
    free(err);
    assert_int_equal(run(args, "", &out, &err), 0); /* no input, no output */
    assert_string_equal(out, "");
    free(out);
    free(err);
}

static void test_contents_bad_arguments(void **state)
{
    (void)state;
    char path[512], args[1024];
    temp_path(path, sizeof path, "small.bsph");
    write_small_model(path);
    char *out, *err;
    snprintf(args, sizeof args, "contents %s --hull 2", path);
    assert_int_equal(run(args, "0 0 0\n", &out, &err), 2);
    assert_string_equal(out, "");
    char want[1024];
    snprintf(want, sizeof want, "bsphull: %s: no hull 2 in submodel 0 (the model has 2 hulls in 2 submodels)\n",
             path);
    assert_string_equal(err, want);
    free(out);
    free(err);
    snprintf(args, sizeof args, "contents %s --hull x", path);
    assert_int_equal(run(args, "0 0 0\n", &out, &err), 2);
    assert_string_equal(out, "");
    assert_non_null(strstr(err, "bsphull: contents: --hull needs an index 0..7\n"));
    free(out);
    free(err);
    snprintf(args, sizeof args, "contents %s --submodel 2", path);
    assert_int_equal(run(args, "0 0 0\n", &out, &err), 2);
    assert_non_null(strstr(err, "no hull 0 in submodel 2"));
    free(out);
    free(err);
    assert_int_equal(run("contents", "0 0 0\n", &out, &err), 2);
    assert_non_null(strstr(err, "contents: needs a .bsph file"));
    free(out);
    free(err);
    snprintf(args, sizeof args, "contents %s --frob", path);
    assert_int_equal(run(args, "0 0 0\n", &out, &err), 2);
    assert_non_null(strstr(err, "contents: unknown option '--frob'"));
    free(out);
    free(err);
}

static void test_bad_files(void **state)
{
    (void)state;
    char path[512], args[1024], want[1024];
    char *out, *err;
    temp_path(path, sizeof path, "missing.bsph");
    snprintf(args, sizeof args, "contents %s", path);
    assert_int_equal(run(args, "0 0 0\n", &out, &err), 1);
    assert_string_equal(out, "");
    snprintf(want, sizeof want, "bsphull: %s: cannot open: No such file or directory (BSP_ERR_IO)\n", path);
    assert_string_equal(err, want);
    free(out);
    free(err);

    temp_path(path, sizeof path, "garbage.bsph");
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    fputs("this is not a model\n", f);
    fclose(f);
    snprintf(args, sizeof args, "info %s", path);
    assert_int_equal(run(args, NULL, &out, &err), 1);
    assert_string_equal(out, "");
    assert_non_null(strstr(err, "(BSP_ERR_MAGIC)\n"));
    free(out);
    free(err);

    /* a model cut short */
    char good[512];
    temp_path(good, sizeof good, "small.bsph");
    write_small_model(good);
    size_t len;
    char *bytes = bsp_test_read_file(good, &len);
    assert_non_null(bytes);
    temp_path(path, sizeof path, "short.bsph");
    f = fopen(path, "wb");
    assert_non_null(f);
    fwrite(bytes, 1, len - 10, f);
    fclose(f);
    free(bytes);
    snprintf(args, sizeof args, "contents %s", path);
    assert_int_equal(run(args, "0 0 0\n", &out, &err), 1);
    assert_string_equal(out, "");
    assert_non_null(strstr(err, "(BSP_ERR_TRUNCATED)\n"));
    free(out);
    free(err);
}

static void test_trace_bisect_move(void **state)
{
    (void)state;
    char path[512], args[1024];
    temp_path(path, sizeof path, "small.bsph");
    write_small_model(path);
    char *out, *err;
    /* down onto z = 0 from 64 over 128 units: the end stays 1/32 above the
     * plane; a free segment; a segment leaving solid; all in solid */
    snprintf(args, sizeof args, "trace %s", path);
    assert_int_equal(run(args,
                         "0 0 64 0 0 -64\n0 0 64 50 0 10\n0 0 -5 0 0 64\n0 0 -5 0 0 -7\n"
                         "1 2 3\n0 0 64 0 0 1e6\n50 0 64 150 0 64\n",
                         &out, &err),
                     1);
    assert_string_equal(out, "0.499755859 0 0 0 0 1\n1 0 0 0 0 0\n1 1 0 0 0 0\n0 1 1 0 0 0\n"
                             "0.499687493 0 0 -1 0 0\n");
    assert_string_equal(err, "bsphull: line 5: expected 6 numbers \"x0 y0 z0 x1 y1 z1\", found 3\n"
                             "bsphull: line 6: query refused (BSP_ERR_RANGE): coordinates must lie "
                             "within +-131072\n");
    free(out);
    free(err);
    /* bisection: the boundary at 64/164 of the segment, found to 1/256 */
    snprintf(args, sizeof args, "bisect %s --depth 8", path);
    assert_int_equal(run(args, "0 0 64 0 0 -100\n0 0 64 0 0 10\n", &out, &err), 0);
    assert_string_equal(out, "1 0.38671875\n0 1\n");
    free(out);
    free(err);
    snprintf(args, sizeof args, "bisect %s --depth 65", path);
    assert_int_equal(run(args, "", NULL, &err), 2);
    assert_non_null(strstr(err, "bsphull: bisect: --depth needs an integer 0..64\n"));
    free(err);
    /* moves: the tool prints what bsp_move gives */
    bsp_error e;
    bsp_model *m = bsp_model_load(path, &e);
    assert_non_null(m);
    const bsp_hull *h = bsp_model_hull(m, 0, 0);
    const float in[3][6] = {{0, 0, 64, 0, 0, -100}, {0, 0, 64, 50, 0, -100}, {10, 0, 5, 300, 0, 0}};
    for (int bounce = 0; bounce < 2; bounce++) {
        bsp_move_options mo = bsp_default_move_options();
        mo.restitution = (float)bounce;
        char want[1024] = "";
        size_t wl = 0;
        for (int i = 0; i < 3; i++) {
            bsp_move_result r = bsp_move(m, h, in[i], in[i] + 3, 0.5f, &mo);
            assert_int_equal(r.status, BSP_OK);
            wl += (size_t)snprintf(want + wl, sizeof want - wl, "%.9g %.9g %.9g %.9g %.9g %.9g\n",
                                   r.end[0] + 0.0, r.end[1] + 0.0, r.end[2] + 0.0, r.velocity[0] + 0.0,
                                   r.velocity[1] + 0.0, r.velocity[2] + 0.0);
        }
        snprintf(args, sizeof args, "move %s --dt 0.5 --restitution %d", path, bounce);
        assert_int_equal(run(args, "0 0 64 0 0 -100\n0 0 64 50 0 -100\n10 0 5 300 0 0\n", &out, &err), 0);
        assert_string_equal(out, want);
        assert_string_equal(err, "");
        free(out);
        free(err);
    }
    bsp_model_free(m);
    /* the wall at x = 100 stops a fast move short of it */
    snprintf(args, sizeof args, "move %s --dt 1", path);
    assert_int_equal(run(args, "10 0 5 300 0 0\n", &out, &err), 0);
    float x;
    assert_int_equal(sscanf(out, "%f", &x), 1);
    assert_true(x < 100 && x > 99.9f);
    free(out);
    free(err);
    assert_int_equal(run(args, "10 0 5 300 0\n", &out, &err), 1);
    assert_string_equal(out, "");
    assert_string_equal(err, "bsphull: line 1: expected 6 numbers \"x y z vx vy vz\", found 5\n");
    free(out);
    free(err);
    snprintf(args, sizeof args, "move %s", path);
    assert_int_equal(run(args, "", NULL, &err), 2);
    assert_non_null(strstr(err, "bsphull: move: needs --dt T\n"));
    free(err);
    snprintf(args, sizeof args, "move %s --dt -1", path);
    assert_int_equal(run(args, "", NULL, &err), 2);
    assert_non_null(strstr(err, "bsphull: move: --dt needs a time step >= 0 (seconds)\n"));
    free(err);
    snprintf(args, sizeof args, "move %s --dt 1 --restitution 2", path);
    assert_int_equal(run(args, "", NULL, &err), 2);
    assert_non_null(strstr(err, "bsphull: move: --restitution needs a number 0..1\n"));
    free(err);
    snprintf(args, sizeof args, "trace %s --dt 1", path);
    assert_int_equal(run(args, "", NULL, &err), 2);
    assert_non_null(strstr(err, "bsphull: trace: unknown option '--dt'\n"));
    free(err);
}

/* The tool's summary line for model m saved to path. */
static void summary_line(char *buf, size_t size, const char *path, const bsp_model *m)
{
    bsp_model_info info = bsp_model_get_info(m);
    snprintf(buf, size, "%s: submodels %d hulls %d planes %d nodes %d dropped_brushes %d mixed_contents %d bytes %zu\n",
             path, info.num_submodels, info.num_hulls, info.num_planes, info.num_nodes, info.dropped_brushes,
             info.mixed_contents_brushes, info.bytes);
}

/* compile IN -o TMP/name with extra args; returns the exit status and
 * checks the summary line against the written model. */
static int compile_level(const char *map, const char *name, const char *extra, char *path, size_t size)
{
    temp_path(path, size, name);
    char args[2048];
    snprintf(args, sizeof args, "compile %s -o %s %s", map, path, extra ? extra : "");
    char *out, *err;
    int st = run(args, NULL, &out, &err);
    if (st == 0) {
        bsp_error e;
        bsp_model *m = bsp_model_load(path, &e);
        assert_non_null(m);
        char want[1024];
        summary_line(want, sizeof want, path, m);
        bsp_model_free(m);
        assert_string_equal(out, want);
        assert_string_equal(err, "");
    } else {
        print_message("compile %s: %s", map, err);
    }
    free(out);
    free(err);
    return st;
}

/* -o /dev/stdout: the model's bytes alone on stdout, the summary on stderr. */
static void test_compile_to_stdout(void **state)
{
    (void)state;
    char *err;
    assert_int_equal(run("compile data/room.map -o /dev/stdout", NULL, NULL, &err), 0);
    char path[512];
    temp_path(path, sizeof path, "stdout.txt");
    bsp_error e;
    bsp_model *m = bsp_model_load(path, &e);
    assert_non_null(m);
    char want[1024];
    summary_line(want, sizeof want, "/dev/stdout", m);
    bsp_model_free(m);
    assert_string_equal(err, want);
    free(err);
}

/* `contents` answers for input lines; exit status must be 0. */
static void assert_contents(const char *path, const char *opts, const char *input, const char *want)
{
    char args[2048];
    snprintf(args, sizeof args, "contents %s %s", path, opts);
    char *out, *err;
    int st = run(args, input, &out, &err);
    if (st != 0 || strcmp(out, want) != 0)
        print_message("contents %s %s:\n%s-> %s%s", path, opts, input, out, err);
    assert_int_equal(st, 0);
    assert_string_equal(out, want);
    assert_string_equal(err, "");
    free(out);
    free(err);
}

static void test_compile_room(void **state)
{
    (void)state;
    char path[512];
    assert_int_equal(compile_level("data/room.map", "room.bsph", NULL, path, sizeof path), 0);
    /* open air, inside the floor slab, inside a pillar, outside the room */
    assert_contents(path, "", "0 0 64\n0 0 -100\n256 256 100\n600 0 64\n", "-1\n-2\n-2\n-1\n");
    /* the player box (-16,-16,-24)..(16,16,32): standing height and pillars */
    assert_contents(path, "--hull 1", "0 0 25\n0 0 23\n200 256 64\n210 256 64\n", "-1\n-2\n-1\n-2\n");
    /* the large box (-32,-32,-24)..(32,32,64) */
    assert_contents(path, "--hull 2", "190 256 64\n195 256 64\n0 0 191\n0 0 193\n", "-1\n-2\n-1\n-2\n");
    char *out, *err, args[1024];
    snprintf(args, sizeof args, "info %s", path);
    assert_int_equal(run(args, NULL, &out, &err), 0);
    assert_non_null(strstr(out, "\nsubmodels 1\nhulls 3\n"));
    assert_non_null(strstr(out, "submodel 0 hull 1 box -16,-16,-24:16,16,32 root "));
    assert_non_null(strstr(out, "submodel 0 hull 2 box -32,-32,-24:32,32,64 root "));
    assert_non_null(strstr(out, "submodel 0 bounds -528,-528,-128:528,528,272\n"));
    free(out);
    free(err);
}

static void test_compile_contents_kinds(void **state)
{
    (void)state;
    char path[512];
    assert_int_equal(compile_level("data/water.map", "water.bsph", NULL, path, sizeof path), 0);
    /* water, slime, lava, the sky ceiling, air */
    assert_contents(path, "--hull 0", "0 0 -64\n-320 0 -64\n320 0 -64\n0 0 264\n0 0 200\n",
                    "-3\n-4\n-5\n-6\n-1\n");
    /* box hulls: liquids absent, sky solid */
    assert_contents(path, "--hull 1", "0 0 -64\n-320 0 -64\n320 0 -64\n0 0 230\n0 0 200\n",
                    "-1\n-1\n-1\n-2\n-1\n");
    assert_int_equal(compile_level("data/clip.map", "clip.bsph", NULL, path, sizeof path), 0);
    assert_contents(path, "", "0 0 64\n0 0 200\n", "-1\n-1\n");
    assert_contents(path, "--hull 1", "0 0 64\n0 0 200\n", "-2\n-1\n");
    assert_int_equal(compile_level("data/door.map", "door.bsph", NULL, path, sizeof path), 0);
    /* the doorway is open in the world; the door is submodel 1; the
     * func_illusionary box collides nowhere */
    assert_contents(path, "", "0 0 64\n288 -224 64\n-256 0 64\n", "-1\n-1\n-1\n");
    assert_contents(path, "--submodel 1", "0 0 64\n0 0 200\n", "-2\n-1\n");
}

static void test_compile_options(void **state)
{
    (void)state;
    char path[512], again[512];
    assert_int_equal(compile_level("data/room.map", "room8.bsph", "--hull -8,-8,-8:8,8,8 --seed 7", path,
                                   sizeof path),
                     0);
    char *out, *err, args[1024];
    snprintf(args, sizeof args, "info %s", path);
    assert_int_equal(run(args, NULL, &out, &err), 0);
    assert_non_null(strstr(out, "\nhulls 2\n"));
    assert_non_null(strstr(out, "submodel 0 hull 0 box 0,0,0:0,0,0 root "));
    assert_non_null(strstr(out, "submodel 0 hull 1 box -8,-8,-8:8,8,8 root "));
    assert_null(strstr(out, "hull 2"));
    free(out);
    free(err);
    assert_contents(path, "--hull 1", "0 0 7\n0 0 9\n", "-2\n-1\n");
    /* the room keeps its entities and faces unless told not to */
    snprintf(args, sizeof args, "info %s", path);
    assert_int_equal(run(args, NULL, &out, &err), 0);
    assert_non_null(strstr(out, "\nentities 3\nfaces "));
    assert_null(strstr(out, "\nfaces 0\n"));
    free(out);
    free(err);
    char bare[512];
    assert_int_equal(compile_level("data/room.map", "roombare.bsph", "--no-faces --no-entities", bare, sizeof bare),
                     0);
    snprintf(args, sizeof args, "info %s", bare);
    assert_int_equal(run(args, NULL, &out, &err), 0);
    assert_non_null(strstr(out, "\nentities 0\nfaces 0\n"));
    free(out);
    free(err);
    /* same seed, same bytes */
    assert_int_equal(compile_level("data/room.map", "room8b.bsph", "--seed 7 --hull -8,-8,-8:8,8,8", again,
                                   sizeof again),
                     0);
    size_t la, lb;
    char *a = bsp_test_read_file(path, &la), *b = bsp_test_read_file(again, &lb);
    assert_non_null(a);
    assert_non_null(b);
    assert_int_equal(la, lb);
    assert_memory_equal(a, b, la);
    free(a);
    free(b);
}

/* The whole pipeline on id's E1M1: `compile` with the default hulls, then
 * `contents` on every hull agrees with brute force over the map's brushes
 * at seeded random points away from any boundary. */
static void test_compile_e1m1_against_brute_force(void **state)
{
    (void)state;
    const uint64_t seed = 1996;
    char path[512];
    assert_int_equal(compile_level("data/e1m1.map", "e1m1.bsph", NULL, path, sizeof path), 0);
    size_t len;
    char *text = bsp_test_read_file("data/e1m1.map", &len);
    assert_non_null(text);
    bsp_brute *brute = bsp_brute_create(text, len);
    free(text);
    assert_non_null(brute);
    const double box[3][2][3] = {
        {{0, 0, 0}, {0, 0, 0}}, {{-16, -16, -24}, {16, 16, 32}}, {{-32, -32, -24}, {32, 32, 64}}};
    bsp_test_rng rng;
    bsp_test_rng_seed(&rng, seed);
    enum { points = 1500 };
    size_t cap = points * 64;
    char *input = malloc(cap), *want = malloc(points * 8);
    assert_non_null(input);
    assert_non_null(want);
    for (int hull = 0; hull < 3; hull++) {
        size_t il = 0, wl = 0;
        int n = 0;
        while (n < points) {
            float p[3];
            double d[3];
            for (int k = 0; k < 3; k++) {
                /* E1M1's world bounds: -608,-432,-608 .. 1520,3072,288 */
                static const double lo[3] = {-640, -460, -640}, hi[3] = {1550, 3100, 320};
                p[k] = (float)bsp_test_rng_uniform(&rng, lo[k], hi[k]);
                d[k] = p[k];
            }
            double margin;
            int c = bsp_brute_contents(brute, 0, box[hull][0], box[hull][1], d, &margin);
            if (margin < 0.05)
                continue;
            il += (size_t)snprintf(input + il, cap - il, "%.9g %.9g %.9g\n", p[0], p[1], p[2]);
            wl += (size_t)snprintf(want + wl, points * 8 - wl, "%d\n", c);
            n++;
        }
        char args[1024], *out, *err;
        snprintf(args, sizeof args, "contents %s --hull %d", path, hull);
        assert_int_equal(run(args, input, &out, &err), 0);
        assert_string_equal(err, "");
        if (strcmp(out, want) != 0) {
            /* name the first disagreeing point */
            const char *a = out, *b = want, *in = input;
            while (*a && *b) {
                const char *ea = strchr(a, '\n'), *eb = strchr(b, '\n'), *ei = strchr(in, '\n');
                if (!ea || !eb || !ei || ea - a != eb - b || strncmp(a, b, (size_t)(ea - a)) != 0) {
                    print_message("seed %llu hull %d: at %.*s the tool says %.*s, brute force %.*s\n",
                                  (unsigned long long)seed, hull, (int)(ei ? ei - in : 0), in,
                                  (int)(ea ? ea - a : 0), a, (int)(eb ? eb - b : 0), b);
                    break;
                }
                a = ea + 1;
                b = eb + 1;
                in = ei + 1;
            }
        }
        assert_string_equal(out, want);
        free(out);
        free(err);
    }
    free(input);
    free(want);
    bsp_brute_free(brute);
}

/* --verbose prints the library's warnings (a dropped brush, by line) on
 * stderr; without it the tool says nothing there. */
static void test_compile_verbose(void **state)
{
    (void)state;
    char map[512], path[512], args[2048];
    char *out, *err;
    temp_path(map, sizeof map, "dropped.map");
    FILE *f = fopen(map, "wb");
    assert_non_null(f);
    fputs("{\n\"classname\" \"worldspawn\"\n{\n"
          "( -64 0 0 ) ( -64 1 0 ) ( -64 0 1 ) t 0 0 0 1 1\n( 64 0 0 ) ( 64 0 1 ) ( 64 1 0 ) t 0 0 0 1 1\n"
          "( 0 -64 0 ) ( 0 -64 1 ) ( 1 -64 0 ) t 0 0 0 1 1\n( 0 64 0 ) ( 1 64 0 ) ( 0 64 1 ) t 0 0 0 1 1\n"
          "( 0 0 -64 ) ( 1 0 -64 ) ( 0 1 -64 ) t 0 0 0 1 1\n( 0 0 64 ) ( 0 1 64 ) ( 1 0 64 ) t 0 0 0 1 1\n}\n"
          "{\n( 0 0 0 ) ( 1 0 0 ) ( 2 0 0 ) t 0 0 0 1 1\n( 0 0 0 ) ( 0 1 0 ) ( 0 0 1 ) t 0 0 0 1 1\n"
          "( 0 0 0 ) ( 0 0 1 ) ( 1 0 0 ) t 0 0 0 1 1\n( 0 0 0 ) ( 1 0 0 ) ( 0 1 0 ) t 0 0 0 1 1\n}\n}\n",
          f);
    fclose(f);
    temp_path(path, sizeof path, "dropped.bsph");
    snprintf(args, sizeof args, "compile %s -o %s --verbose", map, path);
    assert_int_equal(run(args, NULL, &out, &err), 0);
    assert_string_equal(err, "bsphull: warning: line 11: brush dropped: side without a plane (collinear points)\n");
    free(out);
    free(err);
    snprintf(args, sizeof args, "compile %s -o %s", map, path);
    assert_int_equal(run(args, NULL, &out, &err), 0);
    assert_string_equal(err, "");
    free(out);
    free(err);
}

static void test_compile_errors(void **state)
{
    (void)state;
    char map[512], path[512], args[2048], want[1024];
    char *out, *err;
    temp_path(map, sizeof map, "bad.map");
    FILE *f = fopen(map, "wb");
    assert_non_null(f);
    fputs("{\n\"classname\" \"worldspawn\"\n{\n( 0 0 0 ) ( 0 1 0 ) ( 0 0 abc ) t 0 0 0 1 1\n}\n}\n", f);
    fclose(f);
    temp_path(path, sizeof path, "bad.bsph");
    snprintf(args, sizeof args, "compile %s -o %s", map, path);
    assert_int_equal(run(args, NULL, &out, &err), 1);
    assert_string_equal(out, "");
    snprintf(want, sizeof want,
             "bsphull: %s: line 4: expected number (z of point 3), found 'abc' (BSP_ERR_PARSE)\n", map);
    assert_string_equal(err, want);
    assert_int_equal(access(path, F_OK), -1); /* nothing written */
    free(out);
    free(err);

    static const struct {
        const char *args;
        int status;
        const char *message;
    } cases[] = {
        {"compile data/room.map", 2, "bsphull: compile: needs IN.map and -o OUT.bsph\n"},
        {"compile -o x.bsph", 2, "bsphull: compile: needs IN.map and -o OUT.bsph\n"},
        {"compile data/room.map -o", 2, "bsphull: compile: -o needs a file name\n"},
        {"compile data/room.map data/clip.map -o x", 2, "bsphull: compile: unexpected argument 'data/clip.map'\n"},
        {"compile data/room.map -o x --hull 1,2,3:4,5", 2, "bsphull: compile: bad --hull '1,2,3:4,5'"},
        {"compile data/room.map -o x --hull 1,2,3:0,5,6", 2, "bsphull: compile: bad --hull '1,2,3:0,5,6'"},
        {"compile data/room.map -o x --hull 1,2,nan:4,5,6", 2, "bsphull: compile: bad --hull '1,2,nan:4,5,6'"},
        {"compile data/room.map -o x --hull", 2, "bsphull: compile: --hull needs MINX,MINY,MINZ:MAXX,MAXY,MAXZ\n"},
        {"compile data/room.map -o x --seed -1", 2, "bsphull: compile: --seed needs an integer 0..4294967295\n"},
        {"compile data/room.map -o x --seed 4294967296", 2,
         "bsphull: compile: --seed needs an integer 0..4294967295\n"},
        {"compile data/room.map -o x --frob", 2, "bsphull: compile: unknown option '--frob'\n"},
        {"compile data/room.map -o x --hull 0,0,0:1,1,1 --hull 0,0,0:1,1,1 --hull 0,0,0:1,1,1 "
         "--hull 0,0,0:1,1,1 --hull 0,0,0:1,1,1 --hull 0,0,0:1,1,1 --hull 0,0,0:1,1,1 --hull 0,0,0:1,1,1",
         2, "bsphull: compile: at most 7 --hull boxes\n"},
        {"compile data/no_such.map -o x", 1,
         "bsphull: data/no_such.map: cannot read: No such file or directory\n"},
        /* "-" alone is a file name, not an option */
        {"compile - -o x", 1, "bsphull: -: cannot read: No such file or directory\n"},
        {"compile data/room.map -o x --seed ''", 2, "bsphull: compile: --seed needs an integer 0..4294967295\n"},
        {"compile data/room.map -o x --seed 1/", 2, "bsphull: compile: --seed needs an integer 0..4294967295\n"},
        {"compile data/room.map -o x --seed", 2, "bsphull: compile: --seed needs an integer 0..4294967295\n"},
        {"compile data/room.map -o x --contents-rule", 2, "bsphull: compile: --contents-rule needs ericw or id\n"},
        {"compile data/room.map -o x --contents-rule last", 2, "bsphull: compile: --contents-rule needs ericw or id\n"},
        {"compile data/room47.bsp -o x --patch-tolerance", 2,
         "bsphull: compile: --patch-tolerance needs a distance 0.01..64\n"},
        {"compile data/room47.bsp -o x --patch-tolerance 4x", 2,
         "bsphull: compile: --patch-tolerance needs a distance 0.01..64\n"},
        {"compile data/room47.bsp -o x --patch-tolerance 0.001", 2,
         "bsphull: compile: --patch-tolerance needs a distance 0.01..64\n"},
        {"compile data/room47.bsp -o x --patch-tolerance 65", 2,
         "bsphull: compile: --patch-tolerance needs a distance 0.01..64\n"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        int st = run(cases[i].args, NULL, &out, &err);
        if (st != cases[i].status || strncmp(err, cases[i].message, strlen(cases[i].message)) != 0)
            print_message("case %zu: %s -> %d %s", i, cases[i].args, st, err);
        assert_int_equal(st, cases[i].status);
        assert_string_equal(out, "");
        assert_memory_equal(err, cases[i].message, strlen(cases[i].message));
        free(out);
        free(err);
    }
}

/* A Quake 3 level through compile with the options that touch it: the
 * room's arch stops a drop with its patches and not without them;
 * --no-brushes keeps no brush; the seed may carry a '+'. */
static void test_compile_quake3_options(void **state)
{
    (void)state;
    char with[512], without[512], args[1024];
    assert_int_equal(compile_level("data/room47.bsp", "room47.bsph", "--patch-tolerance 8", with, sizeof with), 0);
    assert_int_equal(compile_level("data/room47.bsp", "room47bare.bsph",
                                   "--no-patches --no-brushes --axial-bevels-only --contents-rule id --seed +7",
                                   without, sizeof without),
                     0);
    char *out, *err;
    for (int k = 0; k < 2; k++) {
        snprintf(args, sizeof args, "info %s", k ? without : with);
        assert_int_equal(run(args, NULL, &out, &err), 0);
        assert_non_null(strstr(out, k ? "\nbrushes 0\n" : "\nbrushes 22\n"));
        free(out);
        free(err);
        assert_contents(k ? without : with, "", "0 0 240\n0 0 -8\n", "-1\n-2\n");
        snprintf(args, sizeof args, "trace %s", k ? without : with);
        assert_int_equal(run(args, "0 0 240 0 0 100\n", &out, &err), 0);
        if (k)
            assert_string_equal(out, "1 0 0 0 0 0\n");
        else
            assert_true(strtod(out, NULL) > 0.5 && strtod(out, NULL) < 0.6); /* the crown near z 160 */
        free(out);
        free(err);
    }
    /* the last input line may lack its newline */
    assert_contents(with, "--hull 0", "0 0 240", "-1\n");
    static const char *const restitutions[3] = {"2", "-0.5", "nan"};
    for (int k = 0; k < 3; k++) {
        snprintf(args, sizeof args, "move %s --dt 0.1 --restitution %s", with, restitutions[k]);
        assert_int_equal(run(args, "0 0 240 0 0 -10\n", &out, &err), 2);
        assert_string_equal(out, "");
        assert_memory_equal(err, "bsphull: move: --restitution needs a number 0..1\n", 49);
        free(out);
        free(err);
    }
}

/* Compiled levels where a .bsph goes: a Quake BSP29 with its own hulls
 * (qbsp's room.bsp answers as bsphull's compile of room.map does inside
 * the room), import to a .bsph, a Half-Life BSP30's four hulls, a Quake 3
 * level compiled on the fly, and the errors of each. */
static void test_compiled_levels(void **state)
{
    (void)state;
    assert_contents("data/room.bsp", "", "0 0 64\n0 0 -100\n256 256 100\n", "-1\n-2\n-2\n");
    assert_contents("data/room.bsp", "--hull 1", "0 0 25\n0 0 23\n200 256 64\n210 256 64\n", "-1\n-2\n-1\n-2\n");
    assert_contents("data/room.bsp", "--hull 2", "190 256 64\n195 256 64\n0 0 191\n0 0 193\n", "-1\n-2\n-1\n-2\n");
    char path[512], args[1024], *out, *err;
    temp_path(path, sizeof path, "ramps-hl.bsph");
    snprintf(args, sizeof args, "import data/ramps-hl.bsp -o %s", path);
    assert_int_equal(run(args, NULL, &out, &err), 0);
    assert_non_null(strstr(out, "submodels 1 hulls 4 planes 62 nodes 101 "));
    free(out);
    free(err);
    snprintf(args, sizeof args, "info %s", path);
    assert_int_equal(run(args, NULL, &out, &err), 0);
    assert_non_null(strstr(out, "submodel 0 hull 3 box -16,-16,-18:16,16,18 root "));
    free(out);
    free(err);
    assert_int_equal(run("info data/q3dm6ish.bsp", NULL, &out, &err), 0);
    assert_non_null(strstr(out, "\nsubmodels 10\nhulls 3\n"));
    free(out);
    free(err);
    assert_int_equal(run("import data/room.bsp -o x.bsph --hull -1,-1,-1:1,1,1", NULL, &out, &err), 2);
    assert_non_null(strstr(err, "bsphull: import: data/room.bsp is a compiled Quake level: its hulls are the file's, "
                                "--hull does not apply\n"));
    free(out);
    free(err);
    assert_int_equal(run("compile data/q3dm6ish.bsp -o x.bsph --patch-tolerance 0", NULL, &out, &err), 2);
    assert_non_null(strstr(err, "bsphull: compile: --patch-tolerance needs a distance 0.01..64\n"));
    free(out);
    free(err);
    assert_int_equal(run("info /nonexistent.pk3:maps/x.bsp", NULL, &out, &err), 1);
    assert_string_equal(err, "bsphull: /nonexistent.pk3: cannot open archive: No such file\n");
    free(out);
    free(err);
    assert_int_equal(run("info data/door.map", NULL, &out, &err), 1); /* neither .bsph nor .bsp */
    free(out);
    free(err);
}

/* Replaces each "@M" of pattern by model (a path) into out. */
static void with_model(char *out, size_t size, const char *pattern, const char *model)
{
    size_t n = 0;
    for (const char *p = pattern; *p && n + 1 < size; p++) {
        if (p[0] == '@' && p[1] == 'M') {
            n += (size_t)snprintf(out + n, size - n, "%s", model);
            p++;
        } else {
            out[n++] = *p;
        }
    }
    out[n < size ? n : size - 1] = '\0';
}

/* The query commands' options, one bad value each, the lines a query
 * refuses or cannot read, and the commands' other spellings: exact exit
 * statuses, stdout and the start of stderr ("@M" is a small model). */
static void test_query_arguments(void **state)
{
    (void)state;
    char model[512];
    temp_path(model, sizeof model, "small.bsph");
    write_small_model(model);
    static const struct {
        const char *args, *input;
        int status;
        const char *out, *message;
    } cases[] = {
        {"trace @M --hull", "", 2, "", "bsphull: trace: --hull needs an index 0..7\n"},
        {"trace @M --hull -", "", 2, "", "bsphull: trace: --hull needs an index 0..7\n"},
        {"trace @M --hull 1234567890123456789", "", 2, "", "bsphull: trace: --hull needs an index 0..7\n"},
        {"trace @M --hull 1x", "", 2, "", "bsphull: trace: --hull needs an index 0..7\n"},
        {"trace @M --submodel", "", 2, "", "bsphull: trace: --submodel needs an index >= 0\n"},
        {"trace @M --submodel -1", "", 2, "", "bsphull: trace: --submodel needs an index >= 0\n"},
        {"trace @M --depth 3", "", 2, "", "bsphull: trace: unknown option '--depth'\n"},
        {"trace @M @M", "", 2, "", "bsphull: trace: unexpected argument '@M'\n"},
        {"contents @M -", "", 2, "", "bsphull: contents: unexpected argument '-'\n"},
        {"bisect @M --depth 65", "", 2, "", "bsphull: bisect: --depth needs an integer 0..64\n"},
        {"bisect @M --depth", "", 2, "", "bsphull: bisect: --depth needs an integer 0..64\n"},
        {"move @M", "", 2, "", "bsphull: move: needs --dt T\n"},
        {"move @M --dt", "", 2, "", "bsphull: move: --dt needs a time step >= 0 (seconds)\n"},
        {"move @M --dt -1", "", 2, "", "bsphull: move: --dt needs a time step >= 0 (seconds)\n"},
        {"move @M --dt 1e39", "", 2, "", "bsphull: move: --dt needs a time step >= 0 (seconds)\n"},
        {"move @M --dt 0.1 --restitution 2", "", 2, "", "bsphull: move: --restitution needs a number 0..1\n"},
        {"move @M --dt 0.1 --restitution", "", 2, "", "bsphull: move: --restitution needs a number 0..1\n"},
        {"move @M --dt 0.1 --restitution x", "", 2, "", "bsphull: move: --restitution needs a number 0..1\n"},
        {"move @M --dt 0.1 --bumps 0", "", 2, "", "bsphull: move: --bumps needs an integer 1..64\n"},
        {"move @M --dt 0.1 --bumps", "", 2, "", "bsphull: move: --bumps needs an integer 1..64\n"},
        {"move @M --dt 0.1 --frob", "", 2, "", "bsphull: move: unknown option '--frob'\n"},
        {"info", "", 2, "", "bsphull: info: needs exactly one .bsph file\n"},
        {"info @M @M", "", 2, "", "bsphull: info: needs exactly one .bsph file\n"},
        /* a sign on an index; blanks of every kind between numbers */
        {"contents @M --hull +1 --submodel +0", "0\t0\v30\f\r\n0 0 10\n", 0, "-1\n-2\n", ""},
        {"contents @M", "1e39 0 0\n", 1, "", "bsphull: line 1: number out of float range '1e39' (x y z)\n"},
        {"contents @M", "0 0 abcdefghijklmnopqrstuvwxyz0123456789\n", 1, "",
         "bsphull: line 1: bad number 'abcdefghijklmnopqrstuvwxyz012345...' (x y z)\n"},
        {"trace @M", "1e9 0 0 0 0 0\n", 1, "",
         "bsphull: line 1: query refused (BSP_ERR_RANGE): coordinates must lie within +-"},
        {"bisect @M", "0 0 0 1e9 0 0\n", 1, "",
         "bsphull: line 1: query refused (BSP_ERR_RANGE): coordinates must lie within +-"},
        {"move @M --dt 0.1", "1e9 0 0 0 0 0\n", 1, "",
         "bsphull: line 1: query refused (BSP_ERR_RANGE): coordinates must lie within +-"},
        {"move @M --dt 0.1 --bumps 1", "0 0 64 0 0 0\n", 0, "0 0 64 0 0 0\n", ""},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char args[2048], message[2048];
        with_model(args, sizeof args, cases[i].args, model);
        with_model(message, sizeof message, cases[i].message, model);
        char *out, *err;
        int st = run(args, cases[i].input, &out, &err);
        if (st != cases[i].status || strcmp(out, cases[i].out) != 0 ||
            strncmp(err, message, strlen(message)) != 0)
            print_message("case %zu: %s -> %d '%s' '%s'\n", i, args, st, out, err);
        assert_int_equal(st, cases[i].status);
        assert_string_equal(out, cases[i].out);
        assert_memory_equal(err, message, strlen(message));
        if (!message[0])
            assert_string_equal(err, "");
        free(out);
        free(err);
    }
    char *out, *err;
    assert_int_equal(run("help", NULL, &out, &err), 0);
    assert_non_null(strstr(out, "usage:\n  bsphull compile IN.map"));
    assert_string_equal(err, "");
    free(out);
    free(err);
    assert_int_equal(run("-h", NULL, &out, NULL), 0);
    assert_non_null(strstr(out, "usage:\n  bsphull compile IN.map"));
    free(out);
}

/* Runs `bsphull CMD` (CMD holds its own redirections, stderr to err_path)
 * through the shell; returns the exit status and stderr. */
static int run_shell(const char *cmd_tail, char **err)
{
    char err_path[512], cmd[8192];
    temp_path(err_path, sizeof err_path, "stderr.txt");
    snprintf(cmd, sizeof cmd, "%s %s 2> %s", tool, cmd_tail, err_path);
    int st = system(cmd);
    assert_true(st != -1 && WIFEXITED(st));
    *err = read_all(err_path);
    return WEXITSTATUS(st);
}

/* Standard input that cannot be read (a directory), standard output that
 * cannot be written (/dev/full), an input file that is a directory, an
 * output in a missing directory, and compiled levels where a .bsph is
 * read. */
static void test_io_failures(void **state)
{
    (void)state;
    char model[512], cmd[4096], want[2048], *err;
    temp_path(model, sizeof model, "small.bsph");
    write_small_model(model);
    snprintf(cmd, sizeof cmd, "contents %s < %s > /dev/null", model, tmpdir);
    assert_int_equal(run_shell(cmd, &err), 1);
    assert_string_equal(err, "bsphull: error reading standard input\n");
    free(err);
    if (access("/dev/full", W_OK) == 0) {
        snprintf(cmd, sizeof cmd, "contents %s < /dev/null > /dev/full", model);
        char in[512];
        temp_path(in, sizeof in, "one.txt");
        FILE *f = fopen(in, "wb");
        assert_non_null(f);
        fputs("0 0 10\n", f);
        fclose(f);
        snprintf(cmd, sizeof cmd, "contents %s < %s > /dev/full", model, in);
        assert_int_equal(run_shell(cmd, &err), 1);
        assert_string_equal(err, "bsphull: error writing standard output\n");
        free(err);
    }
    char *out;
    snprintf(cmd, sizeof cmd, "compile %s -o x.bsph", tmpdir);
    assert_int_equal(run(cmd, NULL, &out, &err), 1);
    snprintf(want, sizeof want, "bsphull: %s: cannot read: Is a directory\n", tmpdir);
    assert_string_equal(err, want);
    free(out);
    free(err);
    snprintf(cmd, sizeof cmd, "compile data/room.map --output %s/no/such/dir.bsph -v --contents-rule id", tmpdir);
    assert_int_equal(run(cmd, NULL, &out, &err), 1);
    assert_string_equal(out, "");
    assert_non_null(strstr(err, "(BSP_ERR_IO)\n"));
    free(out);
    free(err);
    assert_int_equal(run("compile data/room.map -o x --contents-rule", NULL, &out, &err), 2);
    assert_non_null(strstr(err, "bsphull: compile: --contents-rule needs ericw or id\n"));
    free(out);
    free(err);
    assert_int_equal(run("compile data/room.map -o x --contents-rule q3", NULL, &out, &err), 2);
    assert_non_null(strstr(err, "bsphull: compile: --contents-rule needs ericw or id\n"));
    free(out);
    free(err);
    assert_int_equal(run("compile data/room.bsp -o x --hull -8,-8,-8:8,8,8", NULL, &out, &err), 2);
    assert_non_null(strstr(err, "bsphull: compile: data/room.bsp is a compiled Quake level: its hulls are the "
                                "file's, --hull does not apply\n"));
    free(out);
    free(err);
    /* a compiled level read where a .bsph is expected, whole and cut short */
    assert_int_equal(run("contents data/room.bsp", "0 0 -100000\n", &out, &err), 0);
    assert_string_equal(out, "-2\n");
    assert_string_equal(err, "");
    free(out);
    free(err);
    size_t len;
    char *bytes = bsp_test_read_file("data/room.bsp", &len);
    assert_non_null(bytes);
    char cut[512];
    temp_path(cut, sizeof cut, "cut.bsp");
    FILE *f = fopen(cut, "wb");
    assert_non_null(f);
    fwrite(bytes, 1, 64, f);
    fclose(f);
    free(bytes);
    snprintf(cmd, sizeof cmd, "info %s", cut);
    assert_int_equal(run(cmd, NULL, &out, &err), 1);
    assert_string_equal(out, "");
    snprintf(want, sizeof want, "bsphull: %s: ", cut);
    assert_memory_equal(err, want, strlen(want));
    free(out);
    free(err);
}

/* ---- .pk3 archives -------------------------------------------------------- */

static uint32_t crc32_of(const unsigned char *p, size_t n)
{
    uint32_t c = 0xFFFFFFFFu;
    for (size_t i = 0; i < n; i++) {
        c ^= p[i];
        for (int k = 0; k < 8; k++)
            c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
    }
    return ~c;
}

static void put16(FILE *f, unsigned v)
{
    fputc((int)(v & 0xFF), f);
    fputc((int)((v >> 8) & 0xFF), f);
}

static void put32(FILE *f, uint32_t v)
{
    put16(f, v & 0xFFFF);
    put16(f, v >> 16);
}

/* A zip of stored (uncompressed) entries, as a .pk3 is: local headers and
 * data, the central directory, its end record. */
static void write_zip(const char *path, int n, const char *const *names, const char *const *files)
{
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    uint32_t offsets[4], crcs[4], sizes[4];
    assert_true(n <= 4);
    for (int i = 0; i < n; i++) {
        size_t len;
        unsigned char *data = (unsigned char *)bsp_test_read_file(files[i], &len);
        assert_non_null(data);
        offsets[i] = (uint32_t)ftell(f);
        crcs[i] = crc32_of(data, len);
        sizes[i] = (uint32_t)len;
        put32(f, 0x04034b50u);
        put16(f, 20), put16(f, 0), put16(f, 0), put16(f, 0), put16(f, 0x21);
        put32(f, crcs[i]), put32(f, sizes[i]), put32(f, sizes[i]);
        put16(f, (unsigned)strlen(names[i])), put16(f, 0);
        fputs(names[i], f);
        fwrite(data, 1, len, f);
        free(data);
    }
    uint32_t cd = (uint32_t)ftell(f);
    for (int i = 0; i < n; i++) {
        put32(f, 0x02014b50u);
        put16(f, 20), put16(f, 20), put16(f, 0), put16(f, 0), put16(f, 0), put16(f, 0x21);
        put32(f, crcs[i]), put32(f, sizes[i]), put32(f, sizes[i]);
        put16(f, (unsigned)strlen(names[i])), put16(f, 0), put16(f, 0), put16(f, 0), put16(f, 0);
        put32(f, 0), put32(f, offsets[i]);
        fputs(names[i], f);
    }
    uint32_t end = (uint32_t)ftell(f);
    put32(f, 0x06054b50u);
    put16(f, 0), put16(f, 0), put16(f, (unsigned)n), put16(f, (unsigned)n);
    put32(f, end - cd), put32(f, cd), put16(f, 0);
    assert_int_equal(fclose(f), 0);
}

/* ARCHIVE.pk3:ENTRY wherever the tool reads a level: a .map and a Quake 3
 * .bsp inside an archive, a missing entry, a file that is no archive, and
 * an entry that is no level where a model is read. A tool built without
 * libzip says what to install instead. */
static void test_pk3_entries(void **state)
{
    (void)state;
    char pk3[512], args[2048], want[2048], out_path[512];
    temp_path(pk3, sizeof pk3, "levels.pk3");
    temp_path(out_path, sizeof out_path, "from_pk3.bsph");
    static const char *const names[2] = {"maps/room.map", "maps/q3dm6ish.bsp"};
    static const char *const files[2] = {"data/room.map", "data/q3dm6ish.bsp"};
    write_zip(pk3, 2, names, files);
    char *out, *err;
    snprintf(args, sizeof args, "compile %s:maps/room.map -o %s", pk3, out_path);
    int st = run(args, NULL, &out, &err);
    if (strstr(err, "needs libzip")) {
        snprintf(want, sizeof want,
                 "bsphull: %s: reading .pk3 archives needs libzip: apt-get install libzip-dev, then rebuild\n", pk3);
        assert_int_equal(st, 1);
        assert_string_equal(err, want);
        free(out);
        free(err);
        return;
    }
    assert_int_equal(st, 0);
    assert_string_equal(err, "");
    free(out);
    free(err);
    /* the same level as compiled from the file itself */
    char direct[512];
    temp_path(direct, sizeof direct, "direct.bsph");
    snprintf(args, sizeof args, "compile data/room.map -o %s", direct);
    assert_int_equal(run(args, NULL, NULL, NULL), 0);
    size_t la, lb;
    char *a = bsp_test_read_file(out_path, &la), *b = bsp_test_read_file(direct, &lb);
    assert_true(a && b);
    assert_int_equal(la, lb);
    assert_memory_equal(a, b, la);
    free(a);
    free(b);

    snprintf(args, sizeof args, "info %s:maps/q3dm6ish.bsp", pk3);
    assert_int_equal(run(args, NULL, &out, &err), 0);
    assert_non_null(strstr(out, "hulls 3\n"));
    assert_string_equal(err, "");
    free(out);
    free(err);

    snprintf(args, sizeof args, "contents %s:maps/nothing.bsp", pk3);
    assert_int_equal(run(args, "0 0 0\n", &out, &err), 1);
    snprintf(want, sizeof want, "bsphull: %s: no entry 'maps/nothing.bsp' in the archive\n", pk3);
    assert_string_equal(err, want);
    free(out);
    free(err);

    snprintf(args, sizeof args, "contents %s:maps/room.map", pk3);
    assert_int_equal(run(args, "0 0 0\n", &out, &err), 1);
    assert_string_equal(out, "");
    snprintf(want, sizeof want, "bsphull: %s:maps/room.map: ", pk3);
    assert_memory_equal(err, want, strlen(want));
    free(out);
    free(err);

    char notzip[512];
    temp_path(notzip, sizeof notzip, "plain.pk3");
    FILE *f = fopen(notzip, "wb");
    assert_non_null(f);
    fputs("not an archive\n", f);
    fclose(f);
    snprintf(args, sizeof args, "compile %s:maps/room.map -o %s", notzip, out_path);
    assert_int_equal(run(args, NULL, &out, &err), 1);
    snprintf(want, sizeof want, "bsphull: %s: cannot open archive: ", notzip);
    assert_memory_equal(err, want, strlen(want));
    free(out);
    free(err);
}

int main(int argc, char **argv)
{
    (void)argc;
    /* BUILD/tests/test_cli -> BUILD/bsphull */
    snprintf(tool, sizeof tool, "%s", argv[0]);
    char *slash = strrchr(tool, '/');
    if (slash)
        *slash = '\0';
    else
        snprintf(tool, sizeof tool, ".");
    size_t n = strlen(tool);
    snprintf(tool + n, sizeof tool - n, "/../bsphull");
    if (access(tool, X_OK) != 0) {
        fprintf(stderr, "test_cli: no tool at %s\n", tool);
        return 1;
    }
    snprintf(tmpdir, sizeof tmpdir, "/tmp/bsphull_test_cli.XXXXXX");
    if (!mkdtemp(tmpdir)) {
        fprintf(stderr, "test_cli: cannot make a temporary directory\n");
        return 1;
    }
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_usage),
        cmocka_unit_test(test_info),
        cmocka_unit_test(test_compile_to_stdout),
        cmocka_unit_test(test_contents_lines),
        cmocka_unit_test(test_contents_bad_arguments),
        cmocka_unit_test(test_bad_files),
        cmocka_unit_test(test_trace_bisect_move),
        cmocka_unit_test(test_compile_room),
        cmocka_unit_test(test_compile_contents_kinds),
        cmocka_unit_test(test_compile_options),
        cmocka_unit_test(test_compile_verbose),
        cmocka_unit_test(test_compile_errors),
        cmocka_unit_test(test_compiled_levels),
        cmocka_unit_test(test_compile_quake3_options),
        cmocka_unit_test(test_compile_e1m1_against_brute_force),
        cmocka_unit_test(test_query_arguments),
        cmocka_unit_test(test_io_failures),
        cmocka_unit_test(test_pk3_entries),
    };
    int failed = cmocka_run_group_tests_name("cli", tests, NULL, NULL);
    char cmd[512];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", tmpdir);
    if (system(cmd) != 0)
        fprintf(stderr, "test_cli: could not remove %s\n", tmpdir);
    return failed;
}
