/* libFuzzer target: a fuzzed but valid model, then fuzzed queries on it,
 * each checked against the promises of include/bsphull.h. Any broken
 * promise traps.
 *
 * The model is either a seeded room of tests/support/synthtree.c with
 * fuzzed options (splits, extent up to the coordinate limit, oblique and
 * solid shares, doors, hulls) or a tree spelled out by the bytes (planes,
 * then nodes in preorder). The queries: point contents (single against
 * many), sweeps with and without options, box sweeps with exact and
 * near-match boxes, moves, bisection, and a world over one hull (insert,
 * submodels, pairs and sphere queries against brute force, world traces,
 * world contents). Points are raw floats (NaN and Inf included), grid
 * values, values up to and past +-131,072, or points within a few float
 * steps of one of the model's planes. */
#include "brush.h" /* bsp_contents_strength */
#include "bsphull.h"
#include "model.h"
#include "synthtree.h"
#include "world.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define FZ_MAX_OPS 96
#define FZ_MAX_OBJECTS 48
#define FZ_MAX_TREE_NODES 64
#define FZ_MAX_TREE_PLANES 16
#define FZ_WORLD_EXACT 65536.0f /* bsp_world's exact range */
#define FZ_MAX_SUBMODELS 4       /* synthtree: 1 + up to 2 doors; trees: 1 */

static void fz_check(int ok)
{
    if (!ok)
        __builtin_trap();
}

/* ---- reading the bytes ------------------------------------------------------- */

typedef struct fz_in {
    const uint8_t *d;
    size_t n, at;
} fz_in;

static uint8_t fz_u8(fz_in *in)
{
    return in->at < in->n ? in->d[in->at++] : 0;
}

static uint16_t fz_u16(fz_in *in)
{
    uint16_t lo = fz_u8(in);
    return (uint16_t)(lo | (uint16_t)(fz_u8(in) << 8));
}

static uint32_t fz_u32(fz_in *in)
{
    uint32_t lo = fz_u16(in);
    return lo | ((uint32_t)fz_u16(in) << 16);
}

static float fz_raw_float(fz_in *in)
{
    uint32_t b = fz_u32(in);
    float f;
    memcpy(&f, &b, sizeof f);
    return f;
}

static float fz_steps(float v, int steps)
{
    for (; steps > 0; steps--)
        v = nextafterf(v, INFINITY);
    for (; steps < 0; steps++)
        v = nextafterf(v, -INFINITY);
    return v;
}

/* A point of one of the kinds the header comment lists. */
static void fz_point(fz_in *in, const bsp_model *m, float p[3])
{
    uint8_t kind = fz_u8(in) % 5;
    if (kind == 0) {
        for (int a = 0; a < 3; a++)
            p[a] = fz_raw_float(in);
        return;
    }
    if (kind == 1 || kind == 4) {
        /* a grid of 1/16 .. 16 units, or out to +-262,144 */
        float scale = kind == 1 ? ldexpf(1.0f, (int)(fz_u8(in) % 9) - 4) : 4.0f;
        for (int a = 0; a < 3; a++)
            p[a] = (float)(int16_t)fz_u16(in) * scale;
        return;
    }
    if (kind == 2) {
        for (int a = 0; a < 3; a++) {
            float v = BSP_MAX_COORD * ((float)fz_u16(in) / 65535.0f) * (fz_u8(in) & 1 ? -1.0f : 1.0f);
            p[a] = fz_steps(v, (int)(fz_u8(in) % 5) - 2);
        }
        return;
    }
    /* within a few float steps of a plane of the model */
    const bsp_plane *planes = bsp_model_planes(m);
    uint32_t np = (uint32_t)bsp_model_get_info(m).num_planes;
    float base[3];
    for (int a = 0; a < 3; a++)
        base[a] = (float)(int16_t)fz_u16(in) * 0.25f;
    if (np == 0) {
        memcpy(p, base, sizeof base);
        return;
    }
    const bsp_plane *pl = &planes[fz_u16(in) % np];
    double off = pl->normal[0] * base[0] + pl->normal[1] * base[1] + pl->normal[2] * base[2] - pl->dist;
    for (int a = 0; a < 3; a++)
        p[a] = fz_steps((float)(base[a] - off * pl->normal[a]), (int)(fz_u8(in) % 9) - 4);
}

/* ---- the model ------------------------------------------------------------------ */

static bsp_model *fz_tree_model(fz_in *in)
{
    bsp_dplane planes[FZ_MAX_TREE_PLANES];
    size_t np = 1 + fz_u8(in) % FZ_MAX_TREE_PLANES;
    for (size_t i = 0; i < np; i++) {
        uint8_t how = fz_u8(in);
        double n[3] = {0, 0, 0};
        if (how & 1) {
            n[how / 2 % 3] = (how & 8) ? -1.0 : 1.0;
        } else {
            for (int a = 0; a < 3; a++)
                n[a] = (double)(int8_t)fz_u8(in);
            double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
            if (len == 0.0) {
                n[2] = 1.0;
                len = 1.0;
            }
            for (int a = 0; a < 3; a++)
                n[a] /= len;
        }
        memcpy(planes[i].normal, n, sizeof n);
        planes[i].dist = (double)(int16_t)fz_u16(in) * ldexp(1.0, (int)(fz_u8(in) % 12) - 4);
    }
    /* preorder: each child slot is a new node or a leaf, as the bytes say */
    bsp_cnode nodes[FZ_MAX_TREE_NODES];
    size_t limit = 1 + fz_u8(in) % FZ_MAX_TREE_NODES, count = 1;
    int32_t pending[2 * FZ_MAX_TREE_NODES];
    size_t sp = 0;
    nodes[0].plane = 0;
    pending[sp++] = 1; /* node 0's back slot, then its front */
    pending[sp++] = 0;
    while (sp > 0) {
        int32_t slot = pending[--sp];
        bsp_cnode *nd = &nodes[slot / 2];
        uint8_t b = fz_u8(in);
        if ((b & 1) && count < limit) {
            int32_t k = (int32_t)count++;
            nodes[k].plane = (int32_t)(fz_u8(in) % np);
            nd->child[slot % 2] = k;
            pending[sp++] = 2 * k + 1;
            pending[sp++] = 2 * k;
        } else {
            nd->child[slot % 2] = -(1 + (b >> 1) % 6);
        }
    }
    bsp_error err;
    return bsp_synth_tree_model(planes, np, nodes, count, 0, &err);
}

static bsp_model *fz_model(fz_in *in)
{
    if (fz_u8(in) & 1)
        return fz_tree_model(in);
    uint64_t seed = fz_u32(in);
    bsp_synth_options o = bsp_synth_defaults();
    static const double extents[4] = {64, 1024, 65536, 131072};
    o.num_splits = 1 + fz_u8(in) % 200;
    o.extent = extents[fz_u8(in) % 4];
    o.oblique_fraction = fz_u8(in) / 255.0;
    o.solid_fraction = fz_u8(in) / 255.0;
    o.water_fraction = (1.0 - o.solid_fraction) * (fz_u8(in) / 510.0);
    o.num_doors = fz_u8(in) % 3;
    o.num_hulls = 1 + fz_u8(in) % 3;
    return bsp_synth_model(seed, &o);
}

/* ---- checks ------------------------------------------------------------------- */

static int fz_finite3(const float v[3])
{
    return isfinite(v[0]) && isfinite(v[1]) && isfinite(v[2]);
}

static int fz_in_range3(const float v[3])
{
    return fabsf(v[0]) <= BSP_MAX_COORD && fabsf(v[1]) <= BSP_MAX_COORD && fabsf(v[2]) <= BSP_MAX_COORD;
}

static int fz_blocks(uint32_t mask, int contents)
{
    return (int)((mask >> (unsigned)(-(contents + 1))) & 1u);
}

static int fz_blocked(const bsp_model *m, const bsp_hull *h, uint32_t mask, const float p[3])
{
    return fz_blocks(mask, bsp_point_contents(m, h, p));
}

/* blocked at p moved by offset (a near-match box's hull frame) */
static int fz_blocked_at(const bsp_model *m, const bsp_hull *h, uint32_t mask, const float p[3],
                         const float offset[3])
{
    float q[3] = {p[0] + offset[0], p[1] + offset[1], p[2] + offset[2]};
    return fz_blocked(m, h, mask, q);
}

static void fz_check_failed_trace(const bsp_trace *tr, const float s[3])
{
    fz_check(tr->fraction == 0.0f && memcmp(tr->end, s, sizeof tr->end) == 0);
    fz_check(!tr->start_solid && !tr->all_solid);
}

/* The sweep promises; s and e in the frame where the hull is tested at
 * p + offset. */
static void fz_check_trace(const bsp_model *m, const bsp_hull *h, uint32_t mask, const float s[3],
                           const float e[3], const float offset[3], const bsp_trace *tr)
{
    fz_check(tr->status == BSP_OK);
    fz_check(tr->fraction >= 0.0f && tr->fraction <= 1.0f);
    int ss = fz_blocked_at(m, h, mask, s, offset);
    fz_check(tr->start_solid == ss);
    if (tr->all_solid) {
        fz_check(ss && tr->fraction == 0.0f && memcmp(tr->end, s, sizeof tr->end) == 0);
        fz_check(fz_blocked_at(m, h, mask, e, offset));
        return;
    }
    if (tr->fraction == 1.0f) {
        fz_check(memcmp(tr->end, e, sizeof tr->end) == 0);
        fz_check(!fz_blocked_at(m, h, mask, e, offset));
        return;
    }
    if (ss && tr->fraction == 0.0f && memcmp(tr->end, s, sizeof tr->end) == 0)
        return;
    fz_check(!fz_blocked_at(m, h, mask, tr->end, offset));
    float n2 = tr->plane.normal[0] * tr->plane.normal[0] + tr->plane.normal[1] * tr->plane.normal[1] +
               tr->plane.normal[2] * tr->plane.normal[2];
    fz_check(fabsf(n2 - 1.0f) < 1e-3f);
}

static const bsp_hull *fz_hull(fz_in *in, const bsp_model *m, int *submodel)
{
    bsp_model_info info = bsp_model_get_info(m);
    *submodel = fz_u8(in) % info.num_submodels;
    return bsp_model_hull(m, *submodel, fz_u8(in) % info.num_hulls);
}

static void fz_op_contents(fz_in *in, const bsp_model *m)
{
    int sub;
    const bsp_hull *h = fz_hull(in, m, &sub);
    float pts[3 * 4];
    for (int i = 0; i < 4; i++)
        fz_point(in, m, pts + 3 * i);
    int many[4];
    bsp_point_contents_many(m, h, pts, 4, many);
    for (int i = 0; i < 4; i++) {
        int c = bsp_point_contents(m, h, pts + 3 * i);
        fz_check(c == many[i] && c <= BSP_CONTENTS_EMPTY && c >= BSP_CONTENTS_SKY);
        if (!fz_finite3(pts + 3 * i))
            fz_check(c == BSP_CONTENTS_SOLID);
    }
}

static void fz_op_trace(fz_in *in, const bsp_model *m, int with_options)
{
    int sub;
    const bsp_hull *h = fz_hull(in, m, &sub);
    float s[3], e[3];
    fz_point(in, m, s);
    fz_point(in, m, e);
    bsp_trace_options o = bsp_default_trace_options();
    if (with_options) {
        uint8_t k = fz_u8(in);
        o.skin = k < 250 ? BSP_SKIN_MAX * (float)k / 249.0f : fz_raw_float(in);
        o.blocking = fz_u32(in);
    }
    bsp_trace tr = with_options ? bsp_trace_line_ex(m, h, s, e, &o) : bsp_trace_line(m, h, s, e);
    bsp_trace again = with_options ? bsp_trace_line_ex(m, h, s, e, &o) : bsp_trace_line(m, h, s, e);
    fz_check(memcmp(&tr, &again, sizeof tr) == 0);
    if (!fz_finite3(s) || !fz_finite3(e)) {
        fz_check(tr.status == BSP_ERR_NONFINITE);
        fz_check_failed_trace(&tr, s);
        return;
    }
    if (!fz_in_range3(s) || !fz_in_range3(e) || !(o.skin >= 0.0f && o.skin <= BSP_SKIN_MAX)) {
        fz_check(tr.status == BSP_ERR_RANGE);
        fz_check_failed_trace(&tr, s);
        return;
    }
    const float zero[3] = {0, 0, 0};
    fz_check_trace(m, h, o.blocking, s, e, zero, &tr);
}

static void fz_op_box(fz_in *in, const bsp_model *m)
{
    int sub;
    const bsp_hull *h = fz_hull(in, m, &sub);
    float mins[3], maxs[3], s[3], e[3];
    uint8_t how = fz_u8(in);
    for (int a = 0; a < 3; a++) {
        /* the hull's box, or one within (or just past) the lookup tolerance */
        float dmin = how & 1 ? (float)((int8_t)fz_u8(in)) * (BSP_HULL_BOX_TOLERANCE / 100.0f) : 0.0f;
        float dmax = how & 2 ? (float)((int8_t)fz_u8(in)) * (BSP_HULL_BOX_TOLERANCE / 100.0f) : 0.0f;
        mins[a] = h->mins[a] + dmin;
        maxs[a] = h->maxs[a] + dmax;
    }
    fz_point(in, m, s);
    fz_point(in, m, e);
    bsp_trace tr = bsp_trace_box(m, sub, mins, maxs, s, e);
    if (tr.status != BSP_OK) {
        fz_check_failed_trace(&tr, s);
        return;
    }
    const bsp_hull *bh = bsp_model_hull_for_box(m, sub, mins, maxs);
    fz_check(bh != NULL);
    float offset[3] = {mins[0] - bh->mins[0], mins[1] - bh->mins[1], mins[2] - bh->mins[2]};
    fz_check_trace(m, bh, BSP_BLOCK_DEFAULT, s, e, offset, &tr);
}

static void fz_op_move(fz_in *in, const bsp_model *m)
{
    int sub;
    const bsp_hull *h = fz_hull(in, m, &sub);
    float pos[3], vel[3];
    fz_point(in, m, pos);
    fz_point(in, m, vel);
    float dt = fz_u8(in) / 64.0f;
    bsp_move_options o = bsp_default_move_options();
    o.max_bumps = fz_u8(in) % 10;
    o.restitution = fz_u8(in) / 250.0f;
    o.skin = BSP_SKIN_MAX * (float)fz_u8(in) / 250.0f;
    o.stop_speed = fz_u8(in) == 0 ? 10.0f : 0.0f;
    bsp_move_result r = bsp_move(m, h, pos, vel, dt, &o);
    if (o.max_bumps < 1 || o.restitution > 1.0f || o.skin > BSP_SKIN_MAX) {
        fz_check(r.status == (fz_finite3(pos) && fz_finite3(vel) ? BSP_ERR_RANGE : BSP_ERR_NONFINITE));
        fz_check(memcmp(r.end, pos, sizeof r.end) == 0);
        return;
    }
    if (r.status != BSP_OK && r.status != BSP_ERR_RANGE) {
        fz_check(memcmp(r.end, pos, sizeof r.end) == 0);
        return;
    }
    if (r.status == BSP_ERR_RANGE && !fz_in_range3(pos)) {
        fz_check(memcmp(r.end, pos, sizeof r.end) == 0);
        return;
    }
    fz_check(r.first_impact >= 0.0f && r.first_impact <= dt);
    fz_check(r.num_planes >= 0 && r.num_planes <= BSP_MOVE_MAX_PLANES);
    if (r.start_solid) {
        fz_check(fz_blocked(m, h, BSP_BLOCK_DEFAULT, pos));
        fz_check(memcmp(r.end, pos, sizeof r.end) == 0);
        return;
    }
    fz_check(fz_in_range3(r.end));
    fz_check(!fz_blocked(m, h, BSP_BLOCK_DEFAULT, r.end));
}

static void fz_op_bisect(fz_in *in, const bsp_model *m)
{
    int sub;
    const bsp_hull *h = fz_hull(in, m, &sub);
    float s[3], e[3];
    fz_point(in, m, s);
    fz_point(in, m, e);
    int depth = (int)(fz_u8(in) % 70) - 2;
    bsp_bisect_result r = bsp_bisect(m, h, s, e, depth);
    if (!fz_finite3(s) || !fz_finite3(e) || !fz_in_range3(s) || !fz_in_range3(e) || depth < 0 ||
        depth > BSP_BISECT_MAX_DEPTH) {
        fz_check(r.status != BSP_OK && memcmp(r.end, s, sizeof r.end) == 0);
        return;
    }
    fz_check(r.status == BSP_OK && r.probes >= 1 && r.probes <= depth + 1);
    if (!r.hit) {
        fz_check(r.fraction == 1.0f && memcmp(r.end, e, sizeof r.end) == 0);
        fz_check(!fz_blocked(m, h, BSP_BLOCK_DEFAULT, e));
        return;
    }
    fz_check(fz_blocked(m, h, BSP_BLOCK_DEFAULT, e));
    fz_check(r.fraction >= 0.0f && r.fraction < 1.0f);
    if (r.fraction == 0.0f)
        fz_check(memcmp(r.end, s, sizeof r.end) == 0);
    else
        fz_check(!fz_blocked(m, h, BSP_BLOCK_DEFAULT, r.end));
}

/* ---- the world ---------------------------------------------------------------------- */

typedef struct fz_world {
    bsp_world *w;
    const bsp_hull *h;
    int hull;
    size_t count;
    float c[FZ_MAX_OBJECTS][3];
    float r[FZ_MAX_OBJECTS];
    uint32_t id[FZ_MAX_OBJECTS];
    int exact; /* every object within the world's exact range */
    int placed[FZ_MAX_SUBMODELS];
    float origin[FZ_MAX_SUBMODELS][3];
} fz_world;

/* A placed submodel whose frame puts p past the coordinate limit: a world
 * trace through it fails with BSP_ERR_RANGE as bsp_trace_line would. */
static int fz_world_local_out_of_range(const fz_world *fw, const float p[3])
{
    for (int k = 0; k < FZ_MAX_SUBMODELS; k++) {
        if (!fw->placed[k])
            continue;
        float l[3] = {p[0] - fw->origin[k][0], p[1] - fw->origin[k][1], p[2] - fw->origin[k][2]};
        if (!fz_in_range3(l))
            return 1;
    }
    return 0;
}

static int fz_world_blocked(const bsp_world *w, const float p[3])
{
    return fz_blocks(BSP_BLOCK_DEFAULT, bsp_world_point_contents(w, p));
}

static void fz_world_insert(fz_in *in, const bsp_model *m, fz_world *fw)
{
    float c[3];
    fz_point(in, m, c);
    uint8_t k = fz_u8(in);
    float radius = k < 200 ? (float)k / 4.0f : fz_raw_float(in);
    uint32_t id = fz_u8(in) == 255 ? BSP_WORLD_NO_ID : (uint32_t)fw->count;
    int status = bsp_world_insert(fw->w, id, c, radius);
    if (!fz_finite3(c) || !isfinite(radius)) {
        fz_check(status == BSP_ERR_NONFINITE);
        return;
    }
    if (radius < 0.0f || id == BSP_WORLD_NO_ID) {
        fz_check(status == BSP_ERR_RANGE);
        return;
    }
    fz_check(status == BSP_OK);
    bsp_world_object o = bsp_world_get_object(fw->w, fw->count);
    fz_check(o.status == BSP_OK && o.id == id && memcmp(o.center, c, sizeof c) == 0 && o.radius == radius);
    fz_check(o.contents == bsp_point_contents(m, fw->h, c));
    memcpy(fw->c[fw->count], c, sizeof c);
    fw->r[fw->count] = radius;
    fw->id[fw->count] = id;
    for (int a = 0; a < 3; a++)
        if (!(fabsf(c[a]) + radius <= FZ_WORLD_EXACT))
            fw->exact = 0;
    fw->count++;
}

static void fz_world_pairs(fz_world *fw)
{
    bsp_world_pair pairs[FZ_MAX_OBJECTS * (FZ_MAX_OBJECTS - 1) / 2];
    bsp_world_count n = bsp_world_pairs(fw->w, pairs, sizeof pairs / sizeof pairs[0]);
    fz_check(n.status == BSP_OK && n.written == n.total);
    size_t brute = 0;
    for (size_t i = 0; i < fw->count; i++)
        for (size_t j = i + 1; j < fw->count; j++)
            brute += (size_t)bsp_world_spheres_overlap(fw->c[i], fw->r[i], fw->c[j], fw->r[j]);
    for (size_t k = 0; k < n.written; k++) {
        uint32_t a = pairs[k].a, b = pairs[k].b;
        fz_check(a < b && b < fw->count);
        fz_check(bsp_world_spheres_overlap(fw->c[a], fw->r[a], fw->c[b], fw->r[b]));
        for (size_t l = 0; l < k; l++)
            fz_check(pairs[l].a != a || pairs[l].b != b);
    }
    if (fw->exact)
        fz_check(n.total == brute);
    /* a short array gets the first ones and the full count */
    bsp_world_pair one;
    bsp_world_count c1 = bsp_world_pairs(fw->w, &one, 1);
    fz_check(c1.status == BSP_OK && c1.total == n.total && c1.written == (n.total > 0));
    if (n.total > 0)
        fz_check(one.a == pairs[0].a && one.b == pairs[0].b);
}

static void fz_world_query(fz_in *in, const bsp_model *m, fz_world *fw)
{
    float c[3];
    fz_point(in, m, c);
    float radius = (float)fz_u8(in);
    uint32_t ids[FZ_MAX_OBJECTS];
    bsp_world_count n = bsp_world_query_sphere(fw->w, c, radius, ids, FZ_MAX_OBJECTS);
    if (!fz_finite3(c)) {
        fz_check(n.status == BSP_ERR_NONFINITE && n.total == 0);
        return;
    }
    fz_check(n.status == BSP_OK && n.written == n.total && n.total <= fw->count);
    size_t brute = 0;
    for (size_t i = 0; i < fw->count; i++)
        brute += (size_t)bsp_world_spheres_overlap(fw->c[i], fw->r[i], c, radius);
    for (size_t k = 0; k < n.written; k++) {
        fz_check(ids[k] < fw->count);
        fz_check(bsp_world_spheres_overlap(fw->c[ids[k]], fw->r[ids[k]], c, radius));
    }
    int exact = fw->exact;
    for (int a = 0; a < 3; a++)
        exact &= fabsf(c[a]) + radius <= FZ_WORLD_EXACT;
    if (exact)
        fz_check(n.total == brute);
}

static void fz_world_trace(fz_in *in, const bsp_model *m, fz_world *fw)
{
    float s[3], e[3];
    fz_point(in, m, s);
    fz_point(in, m, e);
    float radius = (float)fz_u8(in) / 8.0f;
    uint32_t ignore = fz_u8(in) & 1 ? BSP_WORLD_NO_ID : (uint32_t)fz_u8(in);
    bsp_world_trace_result r = bsp_world_trace(fw->w, s, e, radius, ignore);
    if (!fz_finite3(s) || !fz_finite3(e)) {
        fz_check(r.trace.status == BSP_ERR_NONFINITE);
        return;
    }
    if (!fz_in_range3(s) || !fz_in_range3(e) || fz_world_local_out_of_range(fw, s) ||
        fz_world_local_out_of_range(fw, e)) {
        fz_check(r.trace.status == BSP_ERR_RANGE || r.trace.status == BSP_OK);
        return;
    }
    fz_check(r.trace.status == BSP_OK);
    fz_check(r.trace.fraction >= 0.0f && r.trace.fraction <= 1.0f);
    if (r.hit == BSP_WORLD_HIT_NONE) {
        fz_check(r.trace.fraction == 1.0f && memcmp(r.trace.end, e, sizeof e) == 0);
        fz_check(!fz_world_blocked(fw->w, e));
        return;
    }
    if (r.hit == BSP_WORLD_HIT_OBJECT) {
        fz_check(r.object < fw->count && r.object_id == fw->id[r.object] && r.object_id != ignore);
    }
    if (r.trace.fraction == 0.0f && memcmp(r.trace.end, s, sizeof s) == 0 && r.trace.start_solid)
        return;
    if (r.trace.fraction < 1.0f)
        fz_check(!fz_world_blocked(fw->w, r.trace.end));
}

static void fz_op_world(fz_in *in, const bsp_model *m, fz_world *fw)
{
    if (!fw->w) {
        bsp_model_info info = bsp_model_get_info(m);
        fw->hull = fz_u8(in) % info.num_hulls;
        fw->h = bsp_model_hull(m, 0, fw->hull);
        bsp_error err;
        fw->w = bsp_world_create(m, fw->h, &err);
        fz_check(fw->w != NULL);
        bsp_world_begin_frame(fw->w);
        fw->count = 0;
        fw->exact = 1;
    }
    uint8_t op = fz_u8(in) % 8;
    switch (op) {
    case 0:
        bsp_world_begin_frame(fw->w);
        fw->count = 0;
        fw->exact = 1;
        memset(fw->placed, 0, sizeof fw->placed);
        break;
    case 1:
    case 2:
        if (fw->count < FZ_MAX_OBJECTS)
            fz_world_insert(in, m, fw);
        break;
    case 3: {
        int sub = fz_u8(in) % bsp_model_get_info(m).num_submodels;
        float o[3];
        fz_point(in, m, o);
        int status = bsp_world_set_submodel(fw->w, sub, o);
        if (sub == 0) {
            fz_check(status == BSP_ERR_RANGE);
        } else if (!fz_finite3(o)) {
            fz_check(status == BSP_ERR_NONFINITE);
        } else {
            fz_check(status == BSP_OK && sub < FZ_MAX_SUBMODELS);
            fw->placed[sub] = 1;
            memcpy(fw->origin[sub], o, sizeof o);
        }
        break;
    }
    case 4:
        fz_world_pairs(fw);
        break;
    case 5:
        fz_world_query(in, m, fw);
        break;
    case 6:
        fz_world_trace(in, m, fw);
        break;
    default: {
        float p[3];
        fz_point(in, m, p);
        int c = bsp_world_point_contents(fw->w, p);
        fz_check(c <= BSP_CONTENTS_EMPTY && c >= BSP_CONTENTS_SKY);
        if (fz_finite3(p))
            fz_check(bsp_contents_strength(c) >= bsp_contents_strength(bsp_point_contents(m, fw->h, p)));
        break;
    }
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fz_in in = {data, size, 0};
    bsp_model *m = fz_model(&in);
    if (!m)
        return 0;
    fz_world fw;
    memset(&fw, 0, sizeof fw);
    for (int k = 0; k < FZ_MAX_OPS && in.at < in.n; k++) {
        switch (fz_u8(&in) % 8) {
        case 0:
            fz_op_contents(&in, m);
            break;
        case 1:
            fz_op_trace(&in, m, 0);
            break;
        case 2:
            fz_op_trace(&in, m, 1);
            break;
        case 3:
            fz_op_box(&in, m);
            break;
        case 4:
            fz_op_move(&in, m);
            break;
        case 5:
            fz_op_bisect(&in, m);
            break;
        default:
            fz_op_world(&in, m, &fw);
            break;
        }
    }
    bsp_world_free(fw.w);
    bsp_model_free(m);
    return 0;
}
