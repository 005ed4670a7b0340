/* Seeded random run-time models built directly as flat arrays, for tests
 * and benchmarks that need a solid-leaf tree without the compiler.
 *
 * Submodel 0 is a closed room: six axial walls around [-extent, extent]^3
 * (solid outside), whose inside is cut breadth first by num_splits random
 * planes (axial, or oblique with probability oblique_fraction) through
 * random points of the cell's bounding box; each resulting leaf is solid,
 * water or empty by the given fractions. Submodels 1..num_doors are solid
 * axial cubes of half-size door_size around their own origin. Every
 * submodel has num_hulls hulls; hull h of a door is its cube grown by
 * 16 * h, hull h of the room is a copy of hull 0. Nodes are in preorder
 * per hull, front child first, so child > parent. */
#ifndef BSP_SYNTHTREE_H
#define BSP_SYNTHTREE_H

#include "model.h"

#include <stdint.h>

typedef struct bsp_synth_options {
    int num_splits;          /* interior nodes of the room, default 200 */
    double extent;           /* room half-size, default 1024 */
    double oblique_fraction; /* share of non-axial splitting planes, default 0.25 */
    double solid_fraction;   /* share of solid interior leaves, default 0.3 */
    double water_fraction;   /* share of water interior leaves, default 0 */
    int num_doors;           /* submodels 1..num_doors, default 0 */
    double door_size;        /* door cube half-size, default 32 */
    int num_hulls;           /* hulls per submodel, 1..BSP_MAX_HULLS, default 1 */
} bsp_synth_options;

bsp_synth_options bsp_synth_defaults(void);

/* malloc'd model (release with bsp_synth_free); same seed and options ->
 * same model. NULL when out of memory. o NULL = defaults. */
bsp_model *bsp_synth_model(uint64_t seed, const bsp_synth_options *o);
void bsp_synth_free(bsp_model *m);

#endif
