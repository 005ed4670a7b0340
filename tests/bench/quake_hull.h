/* Quake's own hull check, for the rival bench: the hulls of a compiled
 * Quake .bsp as the engine holds them, and the recursive walk of WinQuake's
 * world.c (SV_RecursiveHullCheck) over them. See quake_hull.c. */
#ifndef BSP_QUAKE_HULL_H
#define BSP_QUAKE_HULL_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct bsp_qh_level bsp_qh_level; /* opaque: planes and clipnodes */

/* Reads a BSP29 / BSP2 / 2PSB / BSP30 file through the importer's reader
 * (src/compile/quake_bsp.c, which validates it); hull 0 of model 0 is made
 * from the nodes and leaf contents as the engine's Mod_MakeHull0 does,
 * hulls 1.. are the clipnodes. NULL with a message in err[256]. */
bsp_qh_level *bsp_qh_load(const char *path, char err[256]);
void bsp_qh_free(bsp_qh_level *q);
/* Number of hulls (3 for Quake) and clipnode records of hull h. */
int bsp_qh_num_hulls(const bsp_qh_level *q);
size_t bsp_qh_hull_nodes(const bsp_qh_level *q, int hull);
/* Quake contents of world hull h at p (SV_HullPointContents). */
int bsp_qh_contents(const bsp_qh_level *q, int hull, const float p[3]);

/* SV_RecursiveHullCheck of world hull h from a to b: the fraction where it
 * stops (1 when it does not), with the start / all solid flags. */
typedef struct bsp_qh_trace {
    float fraction;
    float end[3];
    int start_solid, all_solid;
} bsp_qh_trace;
bsp_qh_trace bsp_qh_trace_line(const bsp_qh_level *q, int hull, const float a[3], const float b[3]);

#ifdef __cplusplus
}
#endif

#endif
