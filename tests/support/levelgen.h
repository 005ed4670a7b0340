/* Seeded random .map levels for tests and benchmarks.
 *
 * The text is what src/compile/map.c reads: a worldspawn entity holding
 * num_brushes brushes, then num_entities func_door entities of 1-3 brushes
 * each (submodels 1..num_entities), nothing else. Every brush is a convex,
 * bounded polytope with a real face on each of its sides (no redundant,
 * duplicate or near-parallel planes, no edge shorter than
 * min(1, min_size / 4) units), all of one texture. Each side's three points
 * follow id qbsp's convention: normal = normalize(cross(p0 - p1, p2 - p1))
 * points out of the brush and dist = dot(normal, p1); the points are 64
 * units apart and printed with %.17g, so the planes are the intended ones
 * to the last bit that double arithmetic can keep. */
#ifndef BSP_LEVELGEN_H
#define BSP_LEVELGEN_H

#include <stddef.h>
#include <stdint.h>

typedef struct bsp_levelgen_options {
    int num_brushes;           /* world brushes, default 200 */
    double extent;             /* brushes lie within [-extent, extent]^3, default 1024 */
    double min_size, max_size; /* brush half-size range, default 8..128 */
    double rotated_fraction;   /* share of brushes rotated by a random rotation, default 0.4 */
    double slanted_fraction;   /* share with 1-3 extra random cutting planes, default 0.3 */
    double liquid_fraction;    /* *water / *slime / *lava, default 0.1 */
    double clip_fraction;      /* 'clip' texture, default 0.05 */
    double sky_fraction;       /* 'sky1', default 0.05 */
    int num_entities;          /* func_door entities with 1-3 brushes each, default 2 */
    double valve220_fraction;  /* brushes written in Valve 220 side form, default 0.2 */
    int grid;                  /* axial brushes snap to this grid (0: none), default 16 */
} bsp_levelgen_options;

bsp_levelgen_options bsp_levelgen_defaults(void);

/* malloc'd NUL-terminated .map text (release with free()); *len (may be
 * NULL) gets its length. o NULL = defaults. Same seed and options -> same
 * bytes. NULL when out of memory. Out-of-range options are clamped: counts
 * to >= 0, fractions to [0, 1], extent to >= 16, sizes to
 * 0.5 <= min_size <= max_size <= extent / 2, grid to [0, extent / 2]. */
char *bsp_levelgen(uint64_t seed, const bsp_levelgen_options *o, size_t *len);

/* Terrain as Quake 3 terrain converts to a Quake .map: a seeded heightfield
 * of cells x cells quads of `cell` units (x, y from -cells * cell / 2),
 * heights in [floor + 8, floor + 8 + height], slopes up to about
 * max_slope_deg. Each quad is two triangles (the diagonal drawn either
 * way), each triangle a 5-side prism from its sloped top down to z =
 * floor. Every side is written by its own three points rounded to 3
 * decimals, so neighbours share their planes only to about 1e-3; a
 * far_fraction of the sides have their points moved along the plane by
 * 500..3000 units before rounding (the rounding then tilts the plane as a
 * real conversion does). Then num_walls steep walls (thin boxes, 2..8 units
 * thick, standing on the terrain, rotated about z) and num_wedges thin
 * wedges (5-side prisms whose triangle has a 2..6 degree angle). All world
 * brushes of one texture; no entities. malloc'd text (free()), *len (may
 * be NULL) its length; NULL when out of memory. Same seed and options, same
 * bytes. */
typedef struct bsp_terrain_options {
    int cells;            /* quads per side, default 12 */
    double cell;          /* quad size, default 64 */
    double height;        /* height range above floor + 8, default 384 */
    double max_slope_deg; /* steepest quad slope, default 70 */
    double floor;         /* prisms' bottom z, default -64 */
    double far_fraction;  /* sides given by far points, default 0.2 */
    int num_walls;        /* default 6 */
    int num_wedges;       /* default 6 */
} bsp_terrain_options;

bsp_terrain_options bsp_terrain_defaults(void);
char *bsp_levelgen_terrain(uint64_t seed, const bsp_terrain_options *o, size_t *len);

/* A brush around a sphere, as an editor's tessellated ball: n planes
 * tangent to the sphere of centre c and radius r, their normals drawn
 * uniformly on the unit sphere from seed. out[i] = {nx, ny, nz, dist},
 * the normal pointing out of the brush. */
void bsp_levelgen_sphere_planes(uint64_t seed, int n, const double c[3], double r, double (*out)[4]);
/* A worldspawn holding only that brush: each side by three points 64
 * units apart on its plane (%.17g). malloc'd text (free()), *len (may be
 * NULL) its length; NULL when out of memory. */
char *bsp_levelgen_sphere_map(uint64_t seed, int n, const double c[3], double r, size_t *len);

#endif
