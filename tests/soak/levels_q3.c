/* make test-levels: every Quake 3 level given on the command line (the
 * Makefile passes Debian openarena-data's, extracted from its .pk3
 * archives), patches included, compiled with the default hulls and
 * checked in every hull against brute force over the same brushes and
 * facets (tests/support/brute_level.h: point contents, phantom solid and
 * cracks in box hulls, nesting, sweeps). Prints one name=value line per
 * level and a total; exits non-zero when any check disagreed or a level
 * could not be read.
 *
 *   levels_q3 POINTS SWEEPS LEVEL.bsp... */
#include "brute_level.h"
#include "bsphull_compile.h"
#include "q3_bsp.h"
#include "q3_map.h"
#include "testutil.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *bsp_levels_name(const char *path)
{
    const char *s = strrchr(path, '/');
    return s ? s + 1 : path;
}

int main(int argc, char **argv)
{
    if (argc < 4) {
        fprintf(stderr, "usage: %s POINTS SWEEPS LEVEL.bsp...\n", argv[0]);
        return 2;
    }
    int points = atoi(argv[1]), sweeps = atoi(argv[2]), bad = 0;
    long total_points = 0, total_sweeps = 0, total_disagreements = 0;
    for (int a = 3; a < argc; a++) {
        const char *name = bsp_levels_name(argv[a]);
        size_t len;
        char *bytes = bsp_test_read_file(argv[a], &len);
        bsp_q3_bsp q;
        bsp_error err;
        if (!bytes || bsp_q3_bsp_read(bytes, len, &q, &err) != BSP_OK) {
            printf("level=%s error=\"%s\"\n", name, bytes ? err.message : "cannot read");
            free(bytes);
            bad++;
            continue;
        }
        bsp_compile_options o = bsp_default_compile_options();
        bsp_q3_options q3 = bsp_default_q3_options();
        bsp_model *m = bsp_q3_bsp_model(&q, &o, &q3, &err);
        size_t tlen = 0;
        bsp_q3_map_counts mc;
        char *text = m ? bsp_q3_world_as_map(&q, 1, q3.patch_tolerance, &tlen, &mc) : NULL;
        if (!text) {
            printf("level=%s error=\"%s\"\n", name, m ? "out of memory" : err.message);
            bad++;
        } else {
            bsp_level_counts st;
            memset(&st, 0, sizeof st);
            char msg[1024];
            bsp_check_level_model(name, 1, m, &o, text, tlen, points, sweeps, 1, &st, msg, sizeof msg);
            printf("level=%s brushes=%d patches=%d facets=%ld points=%ld sweeps=%ld disagreements=%ld\n", name,
                   mc.brushes, mc.patches, mc.facets, st.points, st.sweeps.traces, st.disagreements);
            if (st.disagreements)
                printf("level=%s first=\"%s\"\n", name, msg);
            total_points += st.points;
            total_sweeps += st.sweeps.traces;
            total_disagreements += st.disagreements;
            bad += st.disagreements > 0;
            fflush(stdout);
        }
        free(text);
        bsp_model_free(m);
        bsp_q3_bsp_free(&q);
        free(bytes);
    }
    printf("levels=%d points=%ld sweeps=%ld disagreements=%ld failed_levels=%d\n", argc - 3, total_points,
           total_sweeps, total_disagreements, bad);
    return bad ? 1 : 0;
}
