/* Seeded random run-time models built through bsp_model_build, for tests
 * and benchmarks that need a solid-leaf tree of a known shape without the
 * compiler.
 *
 * Submodel 0 is a closed room: six axial walls around [-extent, extent]^3
 * (solid outside), whose inside is cut breadth first by num_splits random
 * planes (axial, or oblique with probability oblique_fraction) through
 * random points of the cell's bounding box; each resulting leaf is solid,
 * water or empty by the given fractions. Submodels 1..num_doors are solid
 * axial cubes of half-size door_size around their own origin. Every
 * submodel has num_hulls hulls; hull h of a door is its cube grown by
 * 16 * h, hull h of the room is a copy of hull 0. */
#ifndef BSP_SYNTHTREE_H
#define BSP_SYNTHTREE_H

#include "model.h"
#include "testutil.h"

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

/* A model (release with bsp_model_free); same seed and options -> same
 * model. NULL when out of memory. o NULL = defaults. */
bsp_model *bsp_synth_model(uint64_t seed, const bsp_synth_options *o);

/* A model of one submodel with one point hull: the tree nodes[] (any
 * order, children index nodes[]) with root `root` over planes[]. NULL and
 * err filled when bsp_model_build refuses it. */
bsp_model *bsp_synth_tree_model(const bsp_dplane *planes, size_t num_planes, const bsp_cnode *nodes,
                                size_t num_nodes, int32_t root, bsp_error *err);
/* A random unit normal: +-1 along a random axis when axial, else a
 * random vector of [-1, 1)^3 normalized (not uniform on the sphere). */
void bsp_synth_random_normal(bsp_test_rng *rng, int axial, double n[3]);
/* The plane x = 0: front (x >= 0) empty, leaf 0; back solid, leaf 1. */
bsp_model *bsp_synth_one_plane(void);
/* A hull that is the single leaf -1 of the given contents. */
bsp_model *bsp_synth_one_leaf(int32_t contents);

#endif
