/* The bsphull tool: compiles .map levels into .bsph models and answers
 * queries on them, one query per input line.
 *
 *   bsphull compile IN.map -o OUT.bsph [--hull MINX,MINY,MINZ:MAXX,MAXY,MAXZ]...
 *                   [--seed N] [--contents-rule ericw|id] [--verbose] [--no-faces] [--no-entities]
 *                   [--no-brushes] [--splitter sah|balance]
 *                   [--axial-bevels-only]   (for comparison: no edge bevels)
 *                   [--no-patches] [--patch-tolerance T]
 *   bsphull import LEVEL.bsp -o OUT.bsph
 *   bsphull info OUT.bsph
 *   bsphull contents OUT.bsph [--hull I] [--submodel S] < "x y z"
 *   bsphull trace OUT.bsph [--hull I] [--submodel S] < "x0 y0 z0 x1 y1 z1"
 *           -> "fraction start_solid all_solid nx ny nz"
 *   bsphull bisect OUT.bsph [--hull I] [--submodel S] [--depth D] < "x0 y0 z0 x1 y1 z1"
 *           -> "hit fraction"
 *   bsphull move OUT.bsph [--hull I] [--submodel S] --dt T [--restitution R] [--bumps N]
 *           < "x y z vx vy vz" -> "x y z vx vy vz"
 *
 * Query output numbers are printed with %.9g (floats round-trip). A bad
 * input line prints a message naming its line number on stderr and nothing
 * on stdout; the remaining lines are still answered and the exit status is
 * 1. A query the library refuses (e.g. a coordinate beyond BSP_MAX_COORD)
 * counts as a bad line. Exit status 2 means bad arguments.
 *
 * Wherever a .bsph is read, a compiled level may be given instead and is
 * imported on the fly: a Quake-family .bsp (BSP29, BSP2, 2PSB, BSP30) with
 * its own hulls, or a Quake 3 .bsp (IBSP 46/47) compiled for the default
 * hulls; ARCHIVE.pk3:ENTRY names a file inside a .pk3 (read with libzip,
 * which only the tool links, and only when built with libzip-dev: make
 * deps-pk3). */
#include "bsphull.h"
#include "bsphull_compile.h"
#include "map.h" /* the .map reader's number syntax, shared by the query lines */
#include "q3_bsp.h"    /* telling the compiled levels apart */
#include "quake_bsp.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#ifdef BSP_CLI_LIBZIP
#include <zip.h>
#endif

#define BSP_CLI_FOUND_MAX 32 /* bytes of a bad token quoted in a message */

static const char bsp_cli_usage_text[] =
    "usage:\n"
    "  bsphull compile IN.map -o OUT.bsph [--hull MINX,MINY,MINZ:MAXX,MAXY,MAXZ]... [--seed N] [--verbose]\n"
    "                  [--no-faces] [--no-entities] [--no-brushes] [--contents-rule ericw|id]\n"
    "                  [--axial-bevels-only] [--splitter sah|balance]\n"
    "      (--splitter: how node planes are chosen: sah, least expected walk cost (default);\n"
    "       balance, fewest cuts and balanced sides, the rule of earlier versions)\n"
    "      (--contents-rule: which side decides a brush whose sides disagree: ericw, the first\n"
    "       side not hint/hintskip (default); id, the last side)\n"
    "      default hulls: point; -16,-16,-24:16,16,32; -32,-32,-24:32,32,64\n"
    "      (given --hull boxes replace the box hulls; hull 0 is always the point hull)\n"
    "      IN may also be a Quake 3 .bsp (IBSP 46/47, brushes compiled for the hulls) or\n"
    "      ARCHIVE.pk3:maps/LEVEL.bsp; a Quake .bsp (BSP29/BSP2/2PSB/BSP30) keeps its own hulls.\n"
    "      Quake 3: [--no-patches] [--patch-tolerance T (4)] (facets within T of the curves)\n"
    "  bsphull import LEVEL.bsp -o OUT.bsph   the same as compile, for a compiled level\n"
    "  bsphull info OUT.bsph\n"
    "  bsphull contents OUT.bsph [--hull I] [--submodel S]   stdin: \"x y z\" -> \"contents\"\n"
    "  bsphull trace OUT.bsph [--hull I] [--submodel S]\n"
    "      stdin: \"x0 y0 z0 x1 y1 z1\" -> \"fraction start_solid all_solid nx ny nz\"\n"
    "  bsphull bisect OUT.bsph [--hull I] [--submodel S] [--depth D (16)]\n"
    "      stdin: \"x0 y0 z0 x1 y1 z1\" -> \"hit fraction\"\n"
    "  bsphull move OUT.bsph [--hull I] [--submodel S] --dt T [--restitution R (0)] [--bumps N (4)]\n"
    "      stdin: \"x y z vx vy vz\" -> \"x y z vx vy vz\"\n"
    "  Numbers are printed with %.9g. A bad line: a message naming it on stderr,\n"
    "  nothing on stdout, exit status 1 (the other lines are still answered).\n";

#if defined(__GNUC__)
__attribute__((format(printf, 1, 2)))
#endif
static int bsp_cli_usage(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fputs("bsphull: ", stderr);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
    fputs(bsp_cli_usage_text, stderr);
    return 2;
}

/* A decimal that fits a finite float. */
static int bsp_cli_float(const char *s, size_t n, float *out)
{
    double d;
    if (bsp_map_decimal(s, n, &d) != BSP_MAP_NUMBER_OK)
        return 0;
    float f = (float)d;
    if (!isfinite(f))
        return 0;
    *out = f;
    return 1;
}

static int bsp_cli_int(const char *s, long long lo, long long hi, long long *out)
{
    size_t n = strlen(s), i = 0;
    if (i < n && (s[i] == '+' || s[i] == '-'))
        i++;
    if (i == n || n > 18)
        return 0;
    for (; i < n; i++)
        if (s[i] < '0' || s[i] > '9')
            return 0;
    long long v = strtoll(s, NULL, 10);
    if (v < lo || v > hi)
        return 0;
    *out = v;
    return 1;
}

/* "MINX,MINY,MINZ:MAXX,MAXY,MAXZ" */
static int bsp_cli_box(const char *s, float mins[3], float maxs[3])
{
    float v[6];
    const char *p = s;
    for (int k = 0; k < 6; k++) {
        char sep = k == 2 ? ':' : k == 5 ? '\0' : ',';
        const char *q = p;
        while (*q && *q != ',' && *q != ':')
            q++;
        if (*q != sep || !bsp_cli_float(p, (size_t)(q - p), &v[k]))
            return 0;
        p = *q ? q + 1 : q;
    }
    for (int k = 0; k < 3; k++) {
        mins[k] = v[k];
        maxs[k] = v[k + 3];
        if (mins[k] > maxs[k])
            return 0;
    }
    return 1;
}

static char *bsp_cli_read_file(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    size_t cap = 1 << 16, n = 0, got;
    char *buf = malloc(cap);
    while (buf && (got = fread(buf + n, 1, cap - n, f)) > 0) {
        n += got;
        if (n == cap) {
            char *nb = cap <= SIZE_MAX / 2 ? realloc(buf, cap * 2) : NULL;
            if (!nb) {
                free(buf);
                buf = NULL;
                break;
            }
            buf = nb;
            cap *= 2;
        }
    }
    int bad = ferror(f);
    fclose(f);
    if (bad) {
        free(buf);
        return NULL;
    }
    *len = n;
    return buf;
}

/* A file, or with ARCHIVE.pk3:ENTRY an entry of a .pk3 (a zip) read with
 * libzip; prints why on failure. */
static char *bsp_cli_read_input(const char *path, size_t *len)
{
    const char *sep = strstr(path, ".pk3:");
    if (!sep) {
        char *text = bsp_cli_read_file(path, len);
        if (!text)
            fprintf(stderr, "bsphull: %s: cannot read: %s\n", path, strerror(errno));
        return text;
    }
    size_t an = (size_t)(sep - path) + 4;
    char *archive = malloc(an + 1);
    if (!archive) {
        fprintf(stderr, "bsphull: out of memory\n");
        return NULL;
    }
    memcpy(archive, path, an);
    archive[an] = '\0';
#ifndef BSP_CLI_LIBZIP
    (void)len;
    fprintf(stderr, "bsphull: %s: reading .pk3 archives needs libzip: apt-get install libzip-dev, then rebuild\n",
            archive);
    free(archive);
    return NULL;
#else
    const char *entry = sep + 5;
    int zerr = 0;
    zip_t *z = zip_open(archive, ZIP_RDONLY, &zerr);
    char *buf = NULL;
    if (!z) {
        zip_error_t ze;
        zip_error_init_with_code(&ze, zerr);
        fprintf(stderr, "bsphull: %s: cannot open archive: %s\n", archive, zip_error_strerror(&ze));
        zip_error_fini(&ze);
        free(archive);
        return NULL;
    }
    zip_stat_t zs;
    zip_file_t *zf = NULL;
    if (zip_stat(z, entry, 0, &zs) != 0 || !(zs.valid & ZIP_STAT_SIZE)) {
        fprintf(stderr, "bsphull: %s: no entry '%s' in the archive\n", archive, entry);
    } else if (zs.size > (zip_uint64_t)1 << 30) {
        fprintf(stderr, "bsphull: %s: entry '%s' is %llu bytes, more than 1 GiB\n", archive, entry,
                (unsigned long long)zs.size);
    } else if (!(zf = zip_fopen(z, entry, 0))) {
        fprintf(stderr, "bsphull: %s: cannot read entry '%s': %s\n", archive, entry, zip_strerror(z));
    } else {
        buf = malloc(zs.size ? (size_t)zs.size : 1);
        zip_int64_t n = buf ? zip_fread(zf, buf, zs.size) : -1;
        if (n < 0 || (zip_uint64_t)n != zs.size) {
            fprintf(stderr, "bsphull: %s: cannot read entry '%s'\n", archive, entry);
            free(buf);
            buf = NULL;
        } else {
            *len = (size_t)zs.size;
        }
        zip_fclose(zf);
    }
    zip_close(z);
    free(archive);
    return buf;
#endif
}

/* True when `path` names the file standard output writes to (-o /dev/stdout,
 * or a shell redirect onto the output), so the summary must not follow the
 * model's bytes there. */
static int bsp_cli_is_stdout(const char *path)
{
    struct stat ps, os;
    if (stat(path, &ps) != 0 || fstat(STDOUT_FILENO, &os) != 0)
        return 0;
    return ps.st_dev == os.st_dev && ps.st_ino == os.st_ino;
}

/* The one-line summary of a saved model: on stdout, or on stderr when the
 * model itself went to stdout (to_stdout: bsp_cli_is_stdout, asked before
 * the save, which may replace the file). */
static void bsp_cli_print_saved(const char *out, const bsp_model *m, int to_stdout)
{
    bsp_model_info info = bsp_model_get_info(m);
    fprintf(to_stdout ? stderr : stdout,
            "%s: submodels %d hulls %d planes %d nodes %d dropped_brushes %d mixed_contents %d bytes %zu\n", out,
           info.num_submodels, info.num_hulls, info.num_planes, info.num_nodes, info.dropped_brushes,
           info.mixed_contents_brushes, info.bytes);
}

/* compile (and its alias import): IN is a .map, a Quake-family .bsp
 * (imported with the file's own hulls) or a Quake 3 .bsp (its brushes
 * compiled for the hulls asked). */
static int bsp_cli_compile(const char *name, int argc, char **argv)
{
    const char *in = NULL, *out = NULL;
    bsp_compile_options opt = bsp_default_compile_options();
    int boxes = 0;
    bsp_q3_options q3opt = bsp_default_q3_options();
    for (int i = 0; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "-o") == 0 || strcmp(a, "--output") == 0) {
            if (++i >= argc)
                return bsp_cli_usage("%s: %s needs a file name", name, a);
            out = argv[i];
        } else if (strcmp(a, "--hull") == 0) {
            if (++i >= argc)
                return bsp_cli_usage("%s: --hull needs MINX,MINY,MINZ:MAXX,MAXY,MAXZ", name);
            if (boxes + 1 >= BSP_MAX_HULLS)
                return bsp_cli_usage("%s: at most %d --hull boxes", name, BSP_MAX_HULLS - 1);
            float mins[3], maxs[3];
            if (!bsp_cli_box(argv[i], mins, maxs))
                return bsp_cli_usage("%s: bad --hull '%s' (expected six finite numbers "
                                     "MINX,MINY,MINZ:MAXX,MAXY,MAXZ with each min <= max)",
                                     name, argv[i]);
            boxes++;
            memcpy(opt.hull_mins[boxes], mins, sizeof mins);
            memcpy(opt.hull_maxs[boxes], maxs, sizeof maxs);
        } else if (strcmp(a, "--seed") == 0) {
            long long seed;
            if (++i >= argc || !bsp_cli_int(argv[i], 0, 4294967295LL, &seed))
                return bsp_cli_usage("%s: --seed needs an integer 0..4294967295", name);
            opt.seed = (uint32_t)seed;
        } else if (strcmp(a, "--splitter") == 0) {
            if (++i >= argc || (strcmp(argv[i], "sah") != 0 && strcmp(argv[i], "balance") != 0))
                return bsp_cli_usage("%s: --splitter needs sah or balance", name);
            opt.splitter = strcmp(argv[i], "sah") == 0 ? BSP_SPLITTER_SAH : BSP_SPLITTER_BALANCE;
        } else if (strcmp(a, "--contents-rule") == 0) {
            if (++i >= argc || (strcmp(argv[i], "ericw") != 0 && strcmp(argv[i], "id") != 0))
                return bsp_cli_usage("%s: --contents-rule needs ericw or id", name);
            opt.contents_rule = strcmp(argv[i], "id") == 0 ? BSP_CONTENTS_RULE_ID : BSP_CONTENTS_RULE_ERICW;
        } else if (strcmp(a, "--no-patches") == 0) {
            q3opt.patches = 0;
        } else if (strcmp(a, "--patch-tolerance") == 0) {
            if (++i >= argc || !bsp_cli_float(argv[i], strlen(argv[i]), &q3opt.patch_tolerance) ||
                !(q3opt.patch_tolerance >= 0.01f && q3opt.patch_tolerance <= 64.0f))
                return bsp_cli_usage("%s: --patch-tolerance needs a distance 0.01..64", name);
        } else if (strcmp(a, "--verbose") == 0 || strcmp(a, "-v") == 0) {
            opt.verbose = 1;
        } else if (strcmp(a, "--no-faces") == 0) {
            opt.store_faces = 0;
        } else if (strcmp(a, "--no-entities") == 0) {
            opt.store_entities = 0;
        } else if (strcmp(a, "--no-brushes") == 0) {
            opt.store_brushes = 0;
        } else if (strcmp(a, "--axial-bevels-only") == 0) {
            opt.axial_bevels_only = 1;
        } else if (a[0] == '-' && a[1] != '\0') {
            return bsp_cli_usage("%s: unknown option '%s'", name, a);
        } else if (!in) {
            in = a;
        } else {
            return bsp_cli_usage("%s: unexpected argument '%s'", name, a);
        }
    }
    if (!in || !out)
        return bsp_cli_usage("%s: needs IN.map and -o OUT.bsph", name);
    if (boxes > 0) {
        /* the given boxes replace the default box hulls; hull 0 stays the point */
        memset(opt.hull_mins[0], 0, sizeof opt.hull_mins[0]);
        memset(opt.hull_maxs[0], 0, sizeof opt.hull_maxs[0]);
        opt.num_hulls = 1 + boxes;
    }
    size_t len;
    char *text = bsp_cli_read_input(in, &len);
    if (!text)
        return 1;
    bsp_error err;
    bsp_model *m;
    if (bsp_quake_bsp_detect(text, len)) {
        if (boxes > 0) {
            free(text);
            return bsp_cli_usage("%s: %s is a compiled Quake level: its hulls are the file's, --hull does not apply",
                                 name, in);
        }
        m = bsp_model_from_quake_bsp(text, len, &err);
    } else if (bsp_q3_bsp_detect(text, len)) {
        m = bsp_model_from_q3_bsp(text, len, &opt, &q3opt, &err);
    } else {
        m = bsp_compile_map(text, len, &opt, &err);
    }
    free(text);
    if (!m) {
        fprintf(stderr, "bsphull: %s: %s (%s)\n", in, err.message, bsp_status_name(err.status));
        return 1;
    }
    int to_stdout = bsp_cli_is_stdout(out);
    int st = bsp_model_save(m, out, &err);
    if (st != BSP_OK) {
        fprintf(stderr, "bsphull: %s (%s)\n", err.message, bsp_status_name(st));
        bsp_model_free(m);
        return 1;
    }
    bsp_cli_print_saved(out, m, to_stdout);
    bsp_model_free(m);
    return 0;
}

/* A .bsph model, or a compiled level imported on the fly: a Quake-family
 * .bsp (BSP29, BSP2, 2PSB, BSP30), told apart by its first bytes. */
static bsp_model *bsp_cli_load(const char *path)
{
    bsp_error err;
    int archived = strstr(path, ".pk3:") != NULL;
    unsigned char head[8];
    FILE *f = archived ? NULL : fopen(path, "rb");
    size_t got = f ? fread(head, 1, sizeof head, f) : 0;
    if (f)
        fclose(f);
    if (!archived && !bsp_quake_bsp_detect(head, got) && !bsp_q3_bsp_detect(head, got)) {
        bsp_model *m = bsp_model_load(path, &err);
        if (!m)
            fprintf(stderr, "bsphull: %s (%s)\n", err.message, bsp_status_name(err.status));
        return m;
    }
    size_t len = 0;
    char *bytes = bsp_cli_read_input(path, &len);
    if (!bytes)
        return NULL;
    bsp_model *m = NULL;
    if (bsp_quake_bsp_detect(bytes, len))
        m = bsp_model_from_quake_bsp(bytes, len, &err);
    else
        m = bsp_model_from_q3_bsp(bytes, len, NULL, NULL, &err);
    free(bytes);
    if (!m)
        fprintf(stderr, "bsphull: %s: %s (%s)\n", path, err.message, bsp_status_name(err.status));
    return m;
}

/* Nodes and distinct planes of one hull: its nodes are the ones reached
 * from its root (an explicit stack; the model was validated at load). */
static void bsp_cli_hull_stats(const bsp_model *m, const bsp_hull *h, int32_t *stack,
                               unsigned char *plane_seen, int num_planes, long *nodes, long *planes)
{
    const bsp_node *nd = bsp_model_nodes(m);
    memset(plane_seen, 0, (size_t)num_planes);
    *nodes = 0;
    *planes = 0;
    if (h->root < 0)
        return;
    size_t top = 0;
    stack[top++] = h->root;
    while (top > 0) {
        int32_t n = stack[--top];
        (*nodes)++;
        if (!plane_seen[nd[n].plane]) {
            plane_seen[nd[n].plane] = 1;
            (*planes)++;
        }
        for (int c = 0; c < 2; c++)
            if (nd[n].child[c] >= 0)
                stack[top++] = nd[n].child[c];
    }
}

static int bsp_cli_info(int argc, char **argv)
{
    if (argc != 1)
        return bsp_cli_usage("info: needs exactly one .bsph file");
    bsp_model *m = bsp_cli_load(argv[0]);
    if (!m)
        return 1;
    bsp_model_info info = bsp_model_get_info(m);
    printf("file %s\n", argv[0]);
    printf("bytes %zu\n", info.bytes);
    printf("submodels %d\n", info.num_submodels);
    printf("hulls %d\n", info.num_hulls);
    printf("planes %d\n", info.num_planes);
    printf("nodes %d\n", info.num_nodes);
    printf("dropped_brushes %d\n", info.dropped_brushes);
    printf("mixed_contents_brushes %d\n", info.mixed_contents_brushes);
    printf("entities %d\n", info.num_entities);
    printf("faces %zu\n", info.num_faces);
    printf("brushes %d\n", info.num_brushes);
    /* one stack slot per node is always enough for a tree walk */
    int32_t *stack = malloc(((size_t)info.num_nodes + 1) * sizeof *stack);
    unsigned char *seen = malloc((size_t)info.num_planes + 1);
    if (!stack || !seen) {
        free(stack);
        free(seen);
        bsp_model_free(m);
        fprintf(stderr, "bsphull: out of memory\n");
        return 1;
    }
    for (int s = 0; s < info.num_submodels; s++) {
        float bmins[3], bmaxs[3];
        bsp_model_submodel_bounds(m, s, bmins, bmaxs);
        printf("submodel %d bounds %.9g,%.9g,%.9g:%.9g,%.9g,%.9g\n", s, bmins[0], bmins[1], bmins[2],
               bmaxs[0], bmaxs[1], bmaxs[2]);
        float origin[3];
        bsp_model_submodel_origin(m, s, origin);
        if (origin[0] != 0 || origin[1] != 0 || origin[2] != 0)
            printf("submodel %d origin %.9g,%.9g,%.9g\n", s, origin[0], origin[1], origin[2]);
        for (int k = 0; k < info.num_hulls; k++) {
            const bsp_hull *h = bsp_model_hull(m, s, k);
            long nodes, planes;
            bsp_cli_hull_stats(m, h, stack, seen, info.num_planes, &nodes, &planes);
            /* bytes: the hull's nodes plus the planes (and plane types) it uses */
            unsigned long bytes = (unsigned long)nodes * sizeof(bsp_node) +
                                  (unsigned long)planes * (sizeof(bsp_plane) + 1);
            printf("submodel %d hull %d box %.9g,%.9g,%.9g:%.9g,%.9g,%.9g root %d nodes %ld planes %ld "
                   "depth %u bytes %lu\n",
                   s, k, h->mins[0], h->mins[1], h->mins[2], h->maxs[0], h->maxs[1], h->maxs[2],
                   (int)h->root, nodes, planes, (unsigned)h->depth, bytes);
        }
    }
    free(stack);
    free(seen);
    bsp_model_free(m);
    return 0;
}

/* ---- line queries ------------------------------------------------------------ */

typedef struct bsp_cli_query {
    const bsp_model *m;
    const bsp_hull *h;
    int depth;            /* bisect: halvings */
    float dt;             /* move: time step (s) */
    bsp_move_options move;
} bsp_cli_query;

/* Answers one line's numbers v: prints the answer and returns 1, or
 * writes why into why and returns 0 (nothing printed). */
typedef int (*bsp_cli_answer)(const bsp_cli_query *q, const float *v, char *why, size_t why_size);

typedef struct bsp_cli_command {
    const char *name;
    int count;         /* numbers per input line */
    const char *shape; /* their names, for messages */
    bsp_cli_answer answer;
} bsp_cli_command;

/* %.9g with no "-0" */
static double bsp_cli_num(float f)
{
    return (double)f + 0.0;
}

static int bsp_cli_status_why(int status, char *why, size_t why_size)
{
    if (status == BSP_ERR_RANGE)
        snprintf(why, why_size, "query refused (%s): coordinates must lie within +-%.9g",
                 bsp_status_name(status), (double)BSP_MAX_COORD);
    else
        snprintf(why, why_size, "query refused (%s)", bsp_status_name(status));
    return 0;
}

static int bsp_cli_contents_answer(const bsp_cli_query *q, const float *v, char *why, size_t why_size)
{
    (void)why;
    (void)why_size;
    printf("%d\n", bsp_point_contents(q->m, q->h, v));
    return 1;
}

static int bsp_cli_trace_answer(const bsp_cli_query *q, const float *v, char *why, size_t why_size)
{
    bsp_trace t = bsp_trace_line(q->m, q->h, v, v + 3);
    if (t.status != BSP_OK)
        return bsp_cli_status_why(t.status, why, why_size);
    printf("%.9g %d %d %.9g %.9g %.9g\n", bsp_cli_num(t.fraction), t.start_solid, t.all_solid,
           bsp_cli_num(t.plane.normal[0]), bsp_cli_num(t.plane.normal[1]), bsp_cli_num(t.plane.normal[2]));
    return 1;
}

static int bsp_cli_bisect_answer(const bsp_cli_query *q, const float *v, char *why, size_t why_size)
{
    bsp_bisect_result r = bsp_bisect(q->m, q->h, v, v + 3, q->depth);
    if (r.status != BSP_OK)
        return bsp_cli_status_why(r.status, why, why_size);
    printf("%d %.9g\n", r.hit, bsp_cli_num(r.fraction));
    return 1;
}

static int bsp_cli_move_answer(const bsp_cli_query *q, const float *v, char *why, size_t why_size)
{
    bsp_move_result r = bsp_move(q->m, q->h, v, v + 3, q->dt, &q->move);
    if (r.status != BSP_OK)
        return bsp_cli_status_why(r.status, why, why_size);
    printf("%.9g %.9g %.9g %.9g %.9g %.9g\n", bsp_cli_num(r.end[0]), bsp_cli_num(r.end[1]),
           bsp_cli_num(r.end[2]), bsp_cli_num(r.velocity[0]), bsp_cli_num(r.velocity[1]),
           bsp_cli_num(r.velocity[2]));
    return 1;
}

static const bsp_cli_command bsp_cli_commands[] = {
    {"contents", 3, "x y z", bsp_cli_contents_answer},
    {"trace", 6, "x0 y0 z0 x1 y1 z1", bsp_cli_trace_answer},
    {"bisect", 6, "x0 y0 z0 x1 y1 z1", bsp_cli_bisect_answer},
    {"move", 6, "x y z vx vy vz", bsp_cli_move_answer},
};

static int bsp_cli_blank(char c)
{
    return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
}

/* Splits one input line into exactly `count` floats; on failure writes a
 * description into why. */
static int bsp_cli_line_floats(const char *s, size_t n, float *v, int count, const char *shape, char *why,
                               size_t why_size)
{
    int got = 0;
    size_t i = 0;
    for (;;) {
        while (i < n && bsp_cli_blank(s[i]))
            i++;
        if (i >= n)
            break;
        size_t start = i;
        while (i < n && !bsp_cli_blank(s[i]))
            i++;
        if (got < count && !bsp_cli_float(s + start, i - start, &v[got])) {
            size_t tl = i - start;
            int finite_double = bsp_map_decimal(s + start, tl, NULL) == BSP_MAP_NUMBER_OK;
            snprintf(why, why_size, "%s '%.*s%s' (%s)", finite_double ? "number out of float range" : "bad number",
                     (int)(tl > BSP_CLI_FOUND_MAX ? BSP_CLI_FOUND_MAX : tl), s + start,
                     tl > BSP_CLI_FOUND_MAX ? "..." : "", shape);
            return 0;
        }
        got++;
    }
    if (got != count) {
        snprintf(why, why_size, "expected %d numbers \"%s\", found %d", count, shape, got);
        return 0;
    }
    return 1;
}

static int bsp_cli_query_loop(const bsp_cli_query *q, const bsp_cli_command *c)
{
    char *line = NULL;
    size_t cap = 0;
    long number = 0;
    int bad = 0;
    ssize_t got;
    while ((got = getline(&line, &cap, stdin)) >= 0) {
        number++;
        size_t n = (size_t)got;
        if (n > 0 && line[n - 1] == '\n')
            n--;
        float v[6];
        char why[160];
        if (!bsp_cli_line_floats(line, n, v, c->count, c->shape, why, sizeof why) ||
            !c->answer(q, v, why, sizeof why)) {
            fprintf(stderr, "bsphull: line %ld: %s\n", number, why);
            bad = 1;
        }
    }
    free(line);
    if (ferror(stdin)) {
        fprintf(stderr, "bsphull: error reading standard input\n");
        return 1;
    }
    if (fflush(stdout) != 0) {
        fprintf(stderr, "bsphull: error writing standard output\n");
        return 1;
    }
    return bad;
}

static int bsp_cli_query_command(const bsp_cli_command *c, int argc, char **argv)
{
    const char *path = NULL, *name = c->name;
    long long hull = 0, submodel = 0, depth = 16, bumps;
    int is_move = c->answer == bsp_cli_move_answer, has_dt = 0;
    bsp_cli_query q;
    memset(&q, 0, sizeof q);
    q.move = bsp_default_move_options();
    for (int i = 0; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "--hull") == 0) {
            if (++i >= argc || !bsp_cli_int(argv[i], 0, BSP_MAX_HULLS - 1, &hull))
                return bsp_cli_usage("%s: --hull needs an index 0..%d", name, BSP_MAX_HULLS - 1);
        } else if (strcmp(a, "--submodel") == 0) {
            if (++i >= argc || !bsp_cli_int(argv[i], 0, 2147483647LL, &submodel))
                return bsp_cli_usage("%s: --submodel needs an index >= 0", name);
        } else if (c->answer == bsp_cli_bisect_answer && strcmp(a, "--depth") == 0) {
            if (++i >= argc || !bsp_cli_int(argv[i], 0, BSP_BISECT_MAX_DEPTH, &depth))
                return bsp_cli_usage("%s: --depth needs an integer 0..%d", name, BSP_BISECT_MAX_DEPTH);
        } else if (is_move && strcmp(a, "--dt") == 0) {
            if (++i >= argc || !bsp_cli_float(argv[i], strlen(argv[i]), &q.dt) || q.dt < 0)
                return bsp_cli_usage("%s: --dt needs a time step >= 0 (seconds)", name);
            has_dt = 1;
        } else if (is_move && strcmp(a, "--restitution") == 0) {
            if (++i >= argc || !bsp_cli_float(argv[i], strlen(argv[i]), &q.move.restitution) ||
                !(q.move.restitution >= 0 && q.move.restitution <= 1))
                return bsp_cli_usage("%s: --restitution needs a number 0..1", name);
        } else if (is_move && strcmp(a, "--bumps") == 0) {
            if (++i >= argc || !bsp_cli_int(argv[i], 1, BSP_MOVE_MAX_BUMPS, &bumps))
                return bsp_cli_usage("%s: --bumps needs an integer 1..%d", name, BSP_MOVE_MAX_BUMPS);
            q.move.max_bumps = (int)bumps;
        } else if (a[0] == '-' && a[1] != '\0') {
            return bsp_cli_usage("%s: unknown option '%s'", name, a);
        } else if (!path) {
            path = a;
        } else {
            return bsp_cli_usage("%s: unexpected argument '%s'", name, a);
        }
    }
    if (!path)
        return bsp_cli_usage("%s: needs a .bsph file", name);
    if (is_move && !has_dt)
        return bsp_cli_usage("%s: needs --dt T", name);
    bsp_model *m = bsp_cli_load(path);
    if (!m)
        return 1;
    bsp_model_info info = bsp_model_get_info(m);
    const bsp_hull *h = bsp_model_hull(m, (int)submodel, (int)hull);
    if (!h) {
        fprintf(stderr, "bsphull: %s: no hull %lld in submodel %lld (the model has %d hulls in %d submodels)\n",
                path, hull, submodel, info.num_hulls, info.num_submodels);
        bsp_model_free(m);
        return 2;
    }
    q.m = m;
    q.h = h;
    q.depth = (int)depth;
    int st = bsp_cli_query_loop(&q, c);
    bsp_model_free(m);
    return st;
}

/* The library's messages (--verbose warnings) on stderr. */
static void bsp_cli_log(int level, const char *message, void *user)
{
    (void)user;
    fprintf(stderr, "bsphull: %s: %s\n", level == BSP_LOG_WARNING ? "warning" : "info", message);
}

int main(int argc, char **argv)
{
    bsp_set_log(bsp_cli_log, NULL);
    if (argc < 2)
        return bsp_cli_usage("missing command");
    const char *cmd = argv[1];
    if (strcmp(cmd, "compile") == 0 || strcmp(cmd, "import") == 0)
        return bsp_cli_compile(cmd, argc - 2, argv + 2);
    if (strcmp(cmd, "info") == 0)
        return bsp_cli_info(argc - 2, argv + 2);
    for (size_t i = 0; i < sizeof bsp_cli_commands / sizeof bsp_cli_commands[0]; i++)
        if (strcmp(cmd, bsp_cli_commands[i].name) == 0)
            return bsp_cli_query_command(&bsp_cli_commands[i], argc - 2, argv + 2);
    if (strcmp(cmd, "--help") == 0 || strcmp(cmd, "-h") == 0 || strcmp(cmd, "help") == 0) {
        fputs(bsp_cli_usage_text, stdout);
        return 0;
    }
    if (strcmp(cmd, "--version") == 0) {
        printf("bsphull %s\n", BSP_VERSION_STRING);
        return 0;
    }
    return bsp_cli_usage("unknown command '%s'", cmd);
}
