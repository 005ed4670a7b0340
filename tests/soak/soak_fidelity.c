/* The checks of tests/test_fidelity.c (tests/support/brute_level.c) on
 * more seeds than `make test` runs: terrain levels (tests/support/
 * levelgen.c, bsp_levelgen_terrain) and random brush levels, every hull,
 * against brute force. Prints one name=value line per kind and exits
 * non-zero on the first disagreement, naming the seed.
 *
 *   soak_fidelity [SEEDS] [FIRST_SEED]     defaults $SOAK_SEEDS or 40, and 1000 */
#include "brute_level.h"
#include "levelgen.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int main(int argc, char **argv)
{
    const char *env = getenv("SOAK_SEEDS");
    int seeds = argc > 1 ? atoi(argv[1]) : env ? atoi(env) : 40;
    unsigned long long first = argc > 2 ? strtoull(argv[2], NULL, 10) : 1000;
    char msg[1024];
    for (int kind = 0; kind < 2; kind++) {
        bsp_level_counts st;
        memset(&st, 0, sizeof st);
        for (int i = 0; i < seeds; i++) {
            unsigned long long seed = first + (unsigned long long)i;
            size_t len;
            char *text;
            if (kind == 0) {
                bsp_terrain_options o = bsp_terrain_defaults();
                o.cells = 8 + (int)(seed % 9);
                o.max_slope_deg = 45 + (double)(seed % 4) * 10;
                text = bsp_levelgen_terrain(seed, &o, &len);
            } else {
                bsp_levelgen_options o = bsp_levelgen_defaults();
                o.num_brushes = 150;
                o.extent = 512;
                text = bsp_levelgen(seed, &o, &len);
            }
            if (!text) {
                fprintf(stderr, "soak_fidelity: out of memory\n");
                return 1;
            }
            int status = bsp_check_level(kind ? "levelgen" : "terrain", seed, text, len, 4000, 1000, &st, msg,
                                         sizeof msg);
            free(text);
            if (status != 0) {
                printf("soak_fidelity: FAILED: %s\n", msg);
                return 1;
            }
        }
        const char *name = kind ? "levelgen" : "terrain";
        printf("soak_fidelity_%s_seeds=%d\n", name, seeds);
        printf("soak_fidelity_%s_points=%ld\n", name, st.points);
        printf("soak_fidelity_%s_sweeps=%ld\n", name, st.sweeps.traces);
        printf("soak_fidelity_%s_start_solid=%ld\n", name, st.sweeps.start_solid);
        printf("soak_fidelity_%s_all_solid=%ld\n", name, st.sweeps.all_solid);
    }
    return 0;
}
