/* Compile-side geometry: planes from .map points, a shared plane pool,
 * windings (convex polygons), brushes (convex polytopes bounded by pooled
 * planes, each side with its face winding) and the exact Minkowski
 * expansion of a brush by a hull's box. Double precision throughout; all
 * memory through bsp_mem_*. Owned by brush.c; used by compile.c and by
 * face builders (the demo). */
#ifndef BSP_BRUSH_H
#define BSP_BRUSH_H

#include "map.h"
#include "model.h"

#include <stddef.h>
#include <stdint.h>

/* ---- tolerances ------------------------------------------------------------ */

/* A normal within this of an axis (per component, as qbsp3's snapping) is
 * made exactly that axis. */
#define BSP_NORMAL_SNAP 1e-5
/* A plane distance within this of an integer is made that integer. Map
 * points are mostly integers; the rounding removes the noise of the
 * normalisation (~1e-13 here) and moves a plane by at most 1e-4, far below
 * the skin (1/32) and the 0.01 at which tests compare against brute force. */
#define BSP_DIST_SNAP 1e-4
/* The thick plane of the tree build (FAQ 1.9's note, 1.20): a point within
 * this of a splitter is on it. Float planes of a 4096-unit level are good
 * to ~5e-4, so a tighter epsilon would only make slivers. The same "on" is
 * used by hidden-face removal (compile.c) and by the plane pool below. */
#define BSP_ON_EPSILON 1e-3
/* Plane pool matching: planes whose normals differ by at most
 * BSP_POOL_NORMAL_EPS per component and whose distances differ by at most
 * BSP_POOL_DIST_EPS share an index (the plane first added stands for all).
 * The distance tolerance is the thick plane, so that two pooled planes with
 * one normal are always more than BSP_ON_EPSILON apart: a face is never
 * "on" a parallel splitter other than its own, and faces of two brushes
 * within the thick plane of each other share one plane, one splitter and
 * the exact coplanar handling of the build. Merging moves a plane by what
 * the thick plane already may: the build puts a fragment within
 * BSP_ON_EPSILON of a splitter wholly on one side. Of two sides of one
 * brush that pool together the later one is dropped, as qbsp drops a
 * duplicate plane.
 * Measured on E1M1's 7,523 sides: sides of one face written from different
 * points agree to 4.5e-13, and distinct planes differ by at least 2 units
 * in distance (same normal) or 0.049 in a normal component, so 874 exact
 * planes become 852 with any distance tolerance from 1e-12 to 1e-3.
 * What this costs the brute-force promise (DESIGN.md: contents agree
 * outside 0.05 of a boundary): at a point p a merged plane is off by at
 * most BSP_POOL_DIST_EPS + BSP_POOL_NORMAL_EPS * (|px| + |py| + |pz|); the
 * thick plane may misplace a boundary by another BSP_ON_EPSILON, and float
 * rounding (model planes and query points) by ~1.6e-3 at the corner of a
 * +-4096 level. So compiled contents can differ from brute force only
 * within 1e-3 + 1e-3 + 1.6e-3 ~ 0.004 of a boundary where merged planes
 * have equal normals (every merge in E1M1), and within
 * 0.0133 + 1e-3 + 1.6e-3 ~ 0.016 in the worst case (normals 1e-6 apart in
 * every component, at that corner): inside 0.05 either way, and the tests'
 * 0.01 covers the first case. (With a 1e-4 distance tolerance the figures
 * were 0.003 and 0.015.) */
#define BSP_POOL_NORMAL_EPS 1e-6
#define BSP_POOL_DIST_EPS BSP_ON_EPSILON
/* A face that lies within BSP_ON_EPSILON of an earlier pooled plane whose
 * normal is within this of its own (per component) takes that plane
 * (bsp_plane_pool_find_face, in every brush built from planes: .map
 * brushes, Quake 3 brushes and patch facets, expanded brushes). Faces that
 * are meant to be one plane but were written with rounded points (a flat
 * patch whose control points are floats, a terrain quad split in two)
 * have normals 1e-6 to 1e-4 apart, more than BSP_POOL_NORMAL_EPS, and
 * their planes cross somewhere near the faces. The tree is exact in
 * double, but a leaf between two such planes is thinner than the float
 * model can place them: at 3,000 units from the origin a float plane is
 * good to ~1.8e-4 (distance 6e-5, normal components 6e-8 times the
 * coordinates), and moving two planes at an angle theta by that much moves
 * their crossing line by 1.8e-4 / theta, tens of units for theta ~ 1e-5.
 * On OpenArena's oa_ctf2 such a leaf, a point of solid inside a patch
 * facet in double, became a sliver 70 units long in the float model, and
 * a line sweep stopped on it 6.5 units from any brush. One plane for faces
 * that are one plane within the thick plane leaves no such leaf; it moves
 * a face by at most BSP_ON_EPSILON, which the build's "on" already may. */
#define BSP_POOL_FACE_NORMAL_EPS 1e-3
/* Face construction: a point within this of a side's plane is on it, so a
 * plane that only touches a brush at an edge or corner leaves no face. */
#define BSP_FACE_EPSILON 1e-5
/* Half size of the square a plane's base winding starts from, and the box
 * outside which a brush vertex means the brush is unbounded. */
#define BSP_BASE_WINDING_SIZE 1048576.0
#define BSP_WORLD_LIMIT 131072.0
/* A brush thinner than this (minimum over its sides of the depth of the
 * brush behind the side) has no volume and is dropped. */
#define BSP_MIN_BRUSH_WIDTH 1e-3

/* ---- what the compiler guarantees ------------------------------------------
 * For every hull of every submodel, with tol = 0.01 (the ~0.004 above,
 * rounded up; tests/test_fidelity.c and make soak check each on every level
 * the tests compile, terrain included, against tests/support/brute*.c):
 * - a point is solid in a box hull only when a brush with collision there
 *   lies within the box grown by tol, and empty only when none overlaps the
 *   box shrunk by tol (no phantom walls, no cracks); point-hull contents
 *   equal the brushes' farther than tol from a boundary;
 * - solid in a hull whose box lies inside another hull's box is solid in
 *   that one too (away from tol of the first's boundary), and solid or sky
 *   in the point hull is solid in every box hull;
 * - a sweep that starts in solid reports all_solid exactly when the brushes
 *   (grown or shrunk by tol) hold the whole segment.
 * The build keeps this with four rules (compile.c, brush.c): a fragment
 * crossing a splitter by less than the thick plane stays whole on its side
 * and the part across goes to the other side as an exact sliver; a piece
 * keeps every side whose plane still bounds it, however thin it is; a
 * piece thinner than the thick plane whose own planes reach more than
 * BSP_ON_EPSILON past it (sides lost because their faces on it have no
 * area) is not split off at all (bsp_brush_split); and a side marked
 * hidden is checked against the fragments actually in the region before a
 * leaf trusts it.
 * Those rules make the tree exact in double. The model's planes are
 * floats, good to ~1.8e-4 at 3,000 units from the origin, and two planes
 * at an angle theta that both bound a leaf move their crossing line by up
 * to 1.8e-4 / theta when rounded: a leaf thinner than that between two
 * planes a few 1e-6 apart in normal can grow into a sliver tens of units
 * long (tests/data/thinphantom.map, OpenArena's oa_ctf2). So faces within
 * the thick plane of an earlier plane take it (BSP_POOL_FACE_NORMAL_EPS),
 * and what remains: two distinct planes used by brushes meet either at an
 * angle above ~BSP_ON_EPSILON / (face size), or where neither has a face
 * within BSP_ON_EPSILON of the other. Faces that meet at angles between
 * 1e-6 and ~1e-4 on purpose and far from the origin (not seen in any level
 * the tests compile) can still leave a float-thin sliver up to
 * 1.8e-4 / theta long; tests/test_fidelity.c test_thin_phantom checks
 * 120,000 line sweeps around the thin brushes of thinphantom.map against
 * brute force. */

/* Texture classes beyond the contents: solid in box hulls only (clip);
 * no collision at all (hint, hintskip; origin, which also gives a brush
 * entity its origin). */
#define BSP_BRUSH_CLIP (-100)
#define BSP_BRUSH_HINT (-101)
#define BSP_BRUSH_ORIGIN (-102)

/* ---- planes ------------------------------------------------------------------ */

/* The plane through three map points exactly as id's qbsp derives it
 * (Quake-Tools qbsp map.c, ParseBrush): normal = normalize(cross(p0 - p1,
 * p2 - p1)), dist = dot(normal, p1); the brush lies on the back side.
 * Then snapped (bsp_plane_snap). Returns 0, or -1 when the points are
 * collinear or not finite (no plane). */
int bsp_plane_from_points(const double p0[3], const double p1[3], const double p2[3],
                          bsp_dplane *out);
/* A normal within BSP_NORMAL_SNAP of an axis becomes that axis exactly; a
 * distance within BSP_DIST_SNAP of an integer becomes it. */
void bsp_plane_snap(bsp_dplane *p);
/* BSP_PLANE_X/Y/Z when the normal is exactly +-that axis, else BSP_PLANE_ANY. */
int bsp_plane_type(const bsp_dplane *p);

/* Planes shared by index: 2k is the canonical orientation (the largest
 * normal component positive, axial planes along +axis), 2k+1 its opposite.
 * Indices depend only on the order of insertion. */
/* Planes of one exact normal, for bsp_plane_pool_find_face. */
typedef struct bsp_pool_group {
    double normal[3];
    int32_t next; /* next group in the same normal hash bucket, -1 none */
} bsp_pool_group;

/* The planes of one group whose distances lie in one span (brush.c,
 * bsp_plane_pool_find_face): the unit its index walks. */
typedef struct bsp_pool_span {
    int32_t group;
    int32_t plane; /* its first plane (the lowest index) */
    int32_t next;  /* next span of the same cell and span key, -1 none */
} bsp_pool_span;

/* One (normal cell, span key) of the face index's open-addressed table. */
typedef struct bsp_pool_slot {
    uint64_t key;  /* the cell and span, packed (brush.c, bsp_pool_slot_key) */
    int32_t head;  /* its first span, -1 for an empty slot */
} bsp_pool_slot;

typedef struct bsp_plane_pool {
    bsp_dplane *planes; /* [num_planes] */
    uint8_t *types;     /* [num_planes] bsp_plane_type of each, apart from the planes: the tree build's
                           scoring reads the type of every candidate, and a byte array of them stays in
                           cache where the 32-byte planes of a large level do not */
    size_t num_planes, max_planes, max_types;
    int32_t *buckets;   /* hash on the distance: first pair in each bucket, -1 none */
    int32_t *next;      /* [num_planes / 2]: next pair in the same bucket */
    size_t num_buckets, max_next;
    /* bsp_plane_pool_find_face's index */
    bsp_pool_group *groups;  /* [num_groups] the distinct normals */
    int32_t *group_buckets;  /* hash on the exact normal: first group in each bucket, -1 none */
    bsp_pool_span *spans;    /* [num_spans] */
    bsp_pool_slot *slots;    /* [num_slots] the spans by normal cell and span key */
    int32_t *plane_group;    /* [num_planes] the group of each plane */
    int32_t *dist_buckets;   /* hash on group and distance: first plane in each bucket, -1 none */
    int32_t *dist_next;      /* [num_planes] next plane in the same distance bucket */
    size_t num_groups, max_groups, num_group_buckets;
    size_t num_spans, max_spans, num_slots, num_used_slots;
    size_t max_plane_group, num_dist_buckets, max_dist_next;
} bsp_plane_pool;

void bsp_plane_pool_init(bsp_plane_pool *pool);
void bsp_plane_pool_free(bsp_plane_pool *pool);
/* Index of the plane (normal, dist) after snapping, adding it (and its
 * opposite) when no plane within the pool tolerance exists. The normal must
 * be unit length. Returns -1 on allocation failure. */
int32_t bsp_plane_pool_find(bsp_plane_pool *pool, const double normal[3], double dist);

/* ---- windings ---------------------------------------------------------------- */

/* A convex polygon, counter-clockwise seen from the front of its plane. */
typedef struct bsp_winding {
    int num_points;
    int max_points;
    double points[][3];
} bsp_winding;

bsp_winding *bsp_winding_alloc(int max_points);
void bsp_winding_free(bsp_winding *w);
bsp_winding *bsp_winding_copy(const bsp_winding *w);
/* The same polygon in the opposite order (for the opposite plane). */
bsp_winding *bsp_winding_reverse(const bsp_winding *w);
/* A square of half size `size` on the plane, centred at normal*dist. */
bsp_winding *bsp_winding_base(const bsp_dplane *p, double size);
/* The point where edge a (signed distance da to p) -> b (db) crosses p,
 * with the components along an axial normal set exactly, so that faces cut
 * by axial planes stay on them. */
void bsp_edge_cross(const double a[3], const double b[3], double da, double db, const bsp_dplane *p,
                    double out[3]);
/* Splits w by p with a thick plane: points within eps of p go to both
 * parts. *front / *back are new windings or NULL when nothing lies on that
 * side; a winding with no point in front goes wholly to the back (also when
 * it lies on the plane), one with no point behind wholly to the front.
 * Returns BSP_OK or BSP_ERR_NOMEM (both outputs NULL). */
int bsp_winding_split(const bsp_winding *w, const bsp_dplane *p, double eps,
                      bsp_winding **front, bsp_winding **back);
/* Keeps the part of *w behind p (qbsp's ClipWinding with the back side
 * kept): no point in front keeps *w whole, no point behind sets it NULL.
 * The old winding is freed when replaced. On BSP_ERR_NOMEM *w is freed
 * and NULL. */
int bsp_winding_chop(bsp_winding **w, const bsp_dplane *p, double eps);
double bsp_winding_area(const bsp_winding *w);
/* Twice the area vector (the sum of the fan's cross products): along the
 * plane's normal for a winding counter-clockwise from the front. */
void bsp_winding_area_vector(const bsp_winding *w, double out[3]);
/* Area-weighted centroid (the vertex average when the area is zero). */
void bsp_winding_center(const bsp_winding *w, double out[3]);
/* The earliest pooled plane (index below `plane`) facing the same way as
 * `plane`, with its normal within BSP_POOL_FACE_NORMAL_EPS per component,
 * that every point of the face w lies within BSP_ON_EPSILON of; -1 when
 * none. */
int32_t bsp_plane_pool_find_face(const bsp_plane_pool *pool, int32_t plane, const bsp_winding *w);

/* ---- brushes ------------------------------------------------------------------- */

/* bsp_side.used: the state of a side in the tree build (compile.c). */
#define BSP_SIDE_OPEN 0   /* may still be needed as a splitter */
#define BSP_SIDE_USED 1   /* its plane is a splitter on the path to the region */
#define BSP_SIDE_HIDDEN 2 /* the face lies inside brushes at least as strong */

typedef struct bsp_side {
    int32_t plane;        /* pool index; the normal points out of the brush */
    int32_t used;         /* BSP_SIDE_* (0 outside the tree build) */
    bsp_winding *winding; /* the face, never NULL in a built brush */
    bsp_winding **visible;/* NULL: all of the face counts; else the parts of it
                             outside other brushes [num_visible >= 1] */
    int num_visible;
} bsp_side;

typedef struct bsp_brush {
    int contents;         /* texture class: BSP_CONTENTS_* or BSP_BRUSH_CLIP */
    int line;             /* .map line of the brush's '{' (0 if none) */
    int num_sides, max_sides;
    bsp_side *sides;
    double mins[3], maxs[3]; /* bounds of the face windings */
} bsp_brush;

/* Why a brush was dropped. */
typedef enum bsp_brush_defect {
    BSP_BRUSH_OK = 0,
    BSP_BRUSH_NO_PLANE,        /* a side's three points are collinear */
    BSP_BRUSH_DUPLICATE_PLANE, /* no longer given: a side on an earlier side's plane is dropped */
    BSP_BRUSH_TOO_FEW_FACES,   /* fewer than 4 sides with a face */
    BSP_BRUSH_NO_VOLUME,       /* empty or thinner than BSP_MIN_BRUSH_WIDTH */
    BSP_BRUSH_UNBOUNDED,       /* open: a face reaches BSP_WORLD_LIMIT */
    BSP_BRUSH_DEFECT_COUNT
} bsp_brush_defect;

/* "duplicate plane" etc.; never NULL. */
const char *bsp_brush_defect_name(int defect);

/* Class of a texture name (case-insensitive): "*slime..." slime, "*lava..."
 * lava, any other "*..." water, "sky..." sky, "clip" BSP_BRUSH_CLIP,
 * "hint" and "hintskip" BSP_BRUSH_HINT, "origin" BSP_BRUSH_ORIGIN, anything
 * else (also "skip") solid. */
int bsp_texture_contents(const char *texture);
/* A brush's class by `rule` (BSP_CONTENTS_RULE_*): ericw-tools' (qbsp
 * map.cc, Brush_GetContents), the first side whose texture is not hint or
 * hintskip decides, BSP_BRUSH_HINT when every side is; id's qbsp, the last
 * side. *mixed (may be NULL) gets the index of the first side, not hint or
 * hintskip, whose class differs from the deciding one (-1 if none): the
 * sides disagree, and qbsp warns. */
int bsp_sides_contents(const bsp_map_side *sides, int num_sides, int rule, int *mixed);
/* Contents a brush of class `cls` has in a point hull (box_hull 0: clip
 * absent) or a box hull (sky and clip solid, liquids absent); EMPTY means
 * the brush is not in that hull (hint and origin brushes are in none). */
int bsp_hull_contents(int cls, int box_hull);

bsp_brush *bsp_brush_alloc(int max_sides);
void bsp_brush_free(bsp_brush *b);
bsp_brush *bsp_brush_copy(const bsp_brush *b);

/* Computes every side's face, the brush's polytope cut out of a large cube
 * plane by plane (polytope.c: near-linear in the sides, vertices shared
 * between faces), or, where the planes meet too closely for that (a
 * plane within BSP_FACE_EPSILON of a whole face), by
 * bsp_brush_clip_faces; drops sides left without a face (their planes do
 * not touch the brush) and sets the bounds. *defect is BSP_BRUSH_OK or
 * why the brush is unusable (the brush is then left as it is). Returns
 * BSP_OK or BSP_ERR_NOMEM. */
int bsp_brush_make_faces(bsp_brush *b, const bsp_plane_pool *pool, int *defect);
/* Every side's face as its plane's base winding clipped by every other
 * side (FAQ 1.9) with the thick plane BSP_FACE_EPSILON, NULL where nothing
 * is left; quadratic in the sides. Sides and bounds are left as they are.
 * Returns BSP_OK or BSP_ERR_NOMEM (every winding NULL then). */
int bsp_brush_clip_faces(bsp_brush *b, const bsp_plane_pool *pool);

/* The brush of .map sides [0, num_sides): planes from the points into the
 * pool, faces, bounds, texture class. *out is NULL and *defect set when the
 * brush is degenerate or unbounded. Returns BSP_OK or BSP_ERR_NOMEM. */
int bsp_brush_from_map(const bsp_map_side *sides, int num_sides, int line,
                       bsp_plane_pool *pool, bsp_brush **out, int *defect);

/* The brush bounded by the given planes (normals out of the brush), e.g.
 * for tests and generated geometry. Same outputs as bsp_brush_from_map. */
int bsp_brush_from_planes(const bsp_dplane *planes, int num_planes, int contents,
                          bsp_plane_pool *pool, bsp_brush **out, int *defect);

/* Exact expansion for a hull's box (DESIGN.md): the brush summed with
 * [-maxs, -mins], so that an origin p is inside the result exactly when the
 * box [p + mins, p + maxs] overlaps the brush. Candidate normals are the
 * brush's side normals, the six axes and normalize(e x axis) for every
 * edge e and axis, both signs; each gets the offset max over vertices v of
 * n.v plus the support of [-maxs, -mins] along n; candidates without a face
 * are dropped. Contents and line are copied. Returns BSP_OK or
 * BSP_ERR_NOMEM; *out is NULL only on failure. */
/* bsp_brush_expand without the edge bevels when edge_bevels is 0: the
 * sides and the axes only (bsp_compile_options.axial_bevels_only). */
int bsp_brush_expand_ex(const bsp_brush *b, const double mins[3], const double maxs[3], int edge_bevels,
                        bsp_plane_pool *pool, bsp_brush **out);
int bsp_brush_expand(const bsp_brush *b, const double mins[3], const double maxs[3],
                     bsp_plane_pool *pool, bsp_brush **out);

/* The planes whose half-spaces, each moved out by a box's support,
 * intersect to exactly the brush summed with that box, for any box
 * (bsp_brush_expand's candidates that are facets of the sum, decided once
 * for all boxes): the brush's sides, the six axial planes and the edge
 * bevels, each at dist = max over vertices v of n.v; the axial planes
 * first, in the order +x, -x, +y, -y, +z, -z. A malloc'd array
 * (bsp_mem_free) in *out, its length in *num. BSP_OK or BSP_ERR_NOMEM. */
int bsp_brush_collision_planes(const bsp_brush *b, const bsp_plane_pool *pool, bsp_dplane **out, int *num);

/* Splits b by pool plane `plane` (FAQ 1.9 for each face and its visible
 * parts, plus the cap face on the plane, marked BSP_SIDE_USED; an open side
 * left without visible parts becomes BSP_SIDE_HIDDEN). When the plane cuts
 * both sides by more than eps and each piece is closed by its own planes
 * (a piece thinner than BSP_ON_EPSILON is checked), *front and *back are
 * the two pieces; otherwise both are NULL. Returns BSP_OK or BSP_ERR_NOMEM. */
int bsp_brush_split(const bsp_brush *b, int32_t plane, const bsp_plane_pool *pool,
                    double eps, bsp_brush **front, bsp_brush **back);
/* bsp_brush_split, moving rather than copying the windings of b that lie
 * wholly on one side of the plane (most of them): when it gives two
 * pieces, b keeps only what it did not hand over and is fit only to be
 * freed; when it gives none (or fails), b is as it was. */
int bsp_brush_split_take(bsp_brush *b, int32_t plane, const bsp_plane_pool *pool, double eps,
                         bsp_brush **front, bsp_brush **back);

/* bsp_winding_classify: where w lies against p with a thick plane of eps,
 * as bsp_winding_split decides it (the same signed distances): BACK when
 * no point is more than eps in front (also when all lie on the plane),
 * FRONT when none is more than eps behind, CUT otherwise. For passes that
 * would split a winding only to keep one whole copy of it. */
#define BSP_WINDING_FRONT 0
#define BSP_WINDING_BACK 1
#define BSP_WINDING_CUT 2
int bsp_winding_classify(const bsp_winding *w, const bsp_dplane *p, double eps);

/* Smallest and largest signed distance of the brush's vertices to p. */
void bsp_brush_plane_range(const bsp_brush *b, const bsp_dplane *p, double *dmin, double *dmax);
double bsp_brush_volume(const bsp_brush *b);
/* Distinct vertices of the brush (within 1e-9) into out[max][3]; returns
 * how many there are (may exceed max; only max are written). */
int bsp_brush_vertices(const bsp_brush *b, double (*out)[3], int max);
/* Strictly inside every side (signed distance < -eps for all). */
int bsp_brush_contains(const bsp_brush *b, const bsp_plane_pool *pool, const double p[3], double eps);

#endif
