/* Euler-step motion (FAQ 1.14): P(t) = A + V t is swept through the hull;
 * at each contact the velocity is clipped against the plane (slide or
 * bounce) and the rest of the step continues from the contact, up to
 * max_bumps sweeps. Against two planes the body slides along their crease,
 * against three it stops, as Quake's SV_FlyMove and PM_SlideMove do.
 * Query side: no allocation, no recursion, const model. */
#include "bsphull.h"
#include "mem.h"
#include "model.h"

#include <math.h>
#include <string.h>

/* A sliding clip removes the velocity into the plane and a little more
 * (1/1024 of it, Quake III's OVERCLIP idea), so that rounding can never
 * leave the body creeping back into the plane it slides on. Bounces with
 * restitution above this already leave the plane. */
#define BSP_MOVE_OVERCLIP (1.0 / 1024.0)

/* A velocity "goes into" a plane when its normal component is below this
 * fraction of the speed: rounding of an exact crease direction or of a
 * motion exactly along a wall stays well inside it. */
#define BSP_MOVE_INTO (-1e-9)

/* Two hit planes are the same constraint when their normals agree this
 * closely. */
#define BSP_MOVE_SAME_NORMAL (1.0 - 1e-9)

bsp_move_options bsp_default_move_options(void)
{
    bsp_move_options o;
    o.max_bumps = 4;
    o.restitution = 0.0f;
    o.skin = BSP_SKIN;
    o.stop_speed = 0.0f;
    return o;
}

int bsp_move_check_options(const bsp_move_options *opt, bsp_error *err)
{
    bsp_error_clear(err);
    if (!opt)
        return BSP_OK;
    if (opt->max_bumps < 1 || opt->max_bumps > BSP_MOVE_MAX_BUMPS)
        return bsp_fail(err, BSP_ERR_RANGE, 0, "bsp_move_options.max_bumps = %d is outside 1..%d",
                        opt->max_bumps, BSP_MOVE_MAX_BUMPS);
    if (!(opt->restitution >= 0 && opt->restitution <= 1))
        return bsp_fail(err, BSP_ERR_RANGE, 0, "bsp_move_options.restitution = %g is outside 0..1",
                        (double)opt->restitution);
    if (!(opt->skin >= 0 && opt->skin <= BSP_SKIN_MAX))
        return bsp_fail(err, BSP_ERR_RANGE, 0, "bsp_move_options.skin = %g is outside 0..%g",
                        (double)opt->skin, (double)BSP_SKIN_MAX);
    if (!(opt->stop_speed >= 0 && isfinite(opt->stop_speed)))
        return bsp_fail(err, BSP_ERR_RANGE, 0,
                        "bsp_move_options.stop_speed = %g is not a finite speed >= 0",
                        (double)opt->stop_speed);
    return BSP_OK;
}

static double bsp_move_dot(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* v clipped against the plane with normal n: the part into the plane is
 * removed (slide) or reflected with restitution e (bounce). */
static void bsp_move_clip(const double v[3], const double n[3], double e, double out[3])
{
    double into = bsp_move_dot(v, n);
    double scale = 1.0 + (e > BSP_MOVE_OVERCLIP ? e : BSP_MOVE_OVERCLIP);
    if (into >= 0) {
        memcpy(out, v, 3 * sizeof *out);
        return;
    }
    for (int a = 0; a < 3; a++)
        out[a] = v[a] - n[a] * into * scale;
}

static int bsp_move_goes_into(const double v[3], const double n[3], double speed)
{
    return bsp_move_dot(v, n) < BSP_MOVE_INTO * speed;
}

/* A velocity after contact with the planes in clip[0..count-1] (the last
 * one just hit) that goes into none of them: the clip against one plane,
 * else the projection on the crease of two, else none (returns 0). */
static int bsp_move_resolve(const double v[3], double e, double (*clip)[3], int count,
                            double out[3])
{
    double speed = sqrt(bsp_move_dot(v, v));
    /* the plane just hit first, then the older ones (Quake III's order) */
    for (int i = count - 1; i >= 0; i--) {
        double cv[3];
        bsp_move_clip(v, clip[i], e, cv);
        int ok = 1;
        for (int j = 0; j < count && ok; j++)
            if (j != i && bsp_move_goes_into(cv, clip[j], speed))
                ok = 0;
        if (ok) {
            memcpy(out, cv, sizeof cv);
            return 1;
        }
    }
    for (int i = count - 1; i >= 0; i--)
        for (int j = i - 1; j >= 0; j--) {
            double dir[3];
            dir[0] = clip[i][1] * clip[j][2] - clip[i][2] * clip[j][1];
            dir[1] = clip[i][2] * clip[j][0] - clip[i][0] * clip[j][2];
            dir[2] = clip[i][0] * clip[j][1] - clip[i][1] * clip[j][0];
            double len = sqrt(bsp_move_dot(dir, dir));
            if (len < 1e-9)
                continue; /* parallel planes: no crease */
            for (int a = 0; a < 3; a++)
                dir[a] /= len;
            double along = bsp_move_dot(dir, v);
            double cv[3] = {dir[0] * along, dir[1] * along, dir[2] * along};
            int ok = 1;
            for (int k = 0; k < count && ok; k++)
                if (k != i && k != j && bsp_move_goes_into(cv, clip[k], speed))
                    ok = 0;
            if (ok) {
                memcpy(out, cv, sizeof cv);
                return 1;
            }
        }
    return 0;
}

static void bsp_move_store(bsp_move_result *r, const float p[3], const double v[3])
{
    memcpy(r->end, p, sizeof r->end);
    for (int a = 0; a < 3; a++)
        r->velocity[a] = (float)v[a];
}

static void bsp_move_touch(bsp_move_result *r, const bsp_plane *pl)
{
    for (int i = 0; i < r->num_planes; i++)
        if (memcmp(&r->planes[i], pl, sizeof *pl) == 0)
            return;
    if (r->num_planes < BSP_MOVE_MAX_PLANES)
        r->planes[r->num_planes++] = *pl;
}

static bsp_move_result bsp_move_failed(int status, const float pos[3], const float vel[3])
{
    bsp_move_result r;
    memset(&r, 0, sizeof r);
    r.status = status;
    if (pos)
        memcpy(r.end, pos, sizeof r.end);
    if (vel)
        memcpy(r.velocity, vel, sizeof r.velocity);
    return r;
}

bsp_move_result bsp_move(const bsp_model *m, const bsp_hull *h, const float pos[3],
                         const float vel[3], float dt, const bsp_move_options *opt)
{
    bsp_move_options o = opt ? *opt : bsp_default_move_options();
    if (!m || !h || !pos || !vel)
        return bsp_move_failed(BSP_ERR_ARGUMENT, pos, vel);
    if (!bsp_finite3(pos) || !bsp_finite3(vel) || !isfinite(dt))
        return bsp_move_failed(BSP_ERR_NONFINITE, pos, vel);
    if (dt < 0 || bsp_move_check_options(&o, NULL) != BSP_OK)
        return bsp_move_failed(BSP_ERR_RANGE, pos, vel);

    bsp_trace_options to = bsp_default_trace_options();
    to.skin = o.skin;

    bsp_move_result r;
    memset(&r, 0, sizeof r);
    r.status = BSP_OK;
    r.first_impact = dt;

    /* A zero-length sweep tests the start (and validates m, h, pos). */
    bsp_trace tr = bsp_trace_line_ex(m, h, pos, pos, &to);
    if (tr.status != BSP_OK)
        return bsp_move_failed(tr.status, pos, vel);
    if (tr.start_solid) {
        r.start_solid = 1;
        memcpy(r.end, pos, sizeof r.end);
        memcpy(r.velocity, vel, sizeof r.velocity);
        return r;
    }

    float p[3] = {pos[0], pos[1], pos[2]};
    double v[3] = {vel[0], vel[1], vel[2]};
    const double primal[3] = {v[0], v[1], v[2]};
    const double e = o.restitution;
    double clip[BSP_MOVE_MAX_BUMPS][3];
    int num_clip = 0;
    double time_left = dt;
    int impact = 0;

    if (sqrt(bsp_move_dot(v, v)) < o.stop_speed)
        v[0] = v[1] = v[2] = 0;

    for (int bump = 0; bump < o.max_bumps; bump++) {
        if (time_left <= 0 || (v[0] == 0 && v[1] == 0 && v[2] == 0))
            break;
        float target[3];
        for (int a = 0; a < 3; a++)
            target[a] = (float)(p[a] + v[a] * time_left);
        tr = bsp_trace_line_ex(m, h, p, target, &to);
        if (tr.status != BSP_OK) {
            /* the step leaves the accepted coordinate range: stay */
            r.status = tr.status;
            break;
        }
        /* p is always a free point: the start was tested, and every
         * sweep's end is free (src/trace.c) */
        if (!BSP_INVARIANT(!tr.start_solid)) {
            v[0] = v[1] = v[2] = 0;
            break;
        }
        if (tr.fraction > 0)
            memcpy(p, tr.end, sizeof p);
        if (tr.fraction == 1.0f) {
            time_left = 0;
            break;
        }
        if (!impact) {
            impact = 1;
            r.first_impact = (float)((dt - time_left) + tr.fraction * time_left);
        }
        time_left -= time_left * tr.fraction;
        bsp_move_touch(&r, &tr.plane);

        double n[3] = {tr.plane.normal[0], tr.plane.normal[1], tr.plane.normal[2]};
        int known = 0;
        for (int i = 0; i < num_clip; i++)
            if (bsp_move_dot(clip[i], n) > BSP_MOVE_SAME_NORMAL)
                known = 1;
        if (!known)
            memcpy(clip[num_clip++], n, sizeof n);

        double nv[3];
        if (known && !bsp_move_goes_into(v, n, sqrt(bsp_move_dot(v, v)))) {
            /* hit a plane again without moving into it: rounding; leave
             * it a little more */
            for (int a = 0; a < 3; a++)
                nv[a] = v[a] + n[a] * BSP_MOVE_OVERCLIP * sqrt(bsp_move_dot(v, v));
        } else if (!bsp_move_resolve(v, e, clip, num_clip, nv)) {
            /* no single plane or crease leaves a way on: a corner */
            v[0] = v[1] = v[2] = 0;
            r.blocked = num_clip >= 3;
            break;
        }
        memcpy(v, nv, sizeof nv);
        /* Sliding into a corner can turn the velocity against where it
         * started; stop instead of oscillating (Quake's primal check). */
        if (e == 0 && bsp_move_dot(v, primal) <= 0) {
            v[0] = v[1] = v[2] = 0;
            r.blocked = num_clip >= 3;
            break;
        }
        if (sqrt(bsp_move_dot(v, v)) < o.stop_speed) {
            v[0] = v[1] = v[2] = 0;
            break;
        }
    }
    bsp_move_store(&r, p, v);
    return r;
}
