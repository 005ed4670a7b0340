/* A game loop on E1M1 through the runtime API alone (bsphull.h, a .bsph
 * image loaded from memory): a player steered at 60 Hz by
 * bsp_controller_step from info_player_start down the entrance ramp, up
 * the two steps of the hall's west ledge through a trigger, into the
 * sliding doors while they open (stopped, sliding along them), onto the
 * lift, pressing its button, riding it down, into the pool, under the
 * bridge to its deep end, sinking to the bottom and climbing the six steps
 * out of the water through a trigger_secret.
 * Doors open as Quake's func_door does (doors.qc: a touch field around a
 * door without a targetname, a button or trigger firing the targetname),
 * triggers are reported by bsp_world_touch, bullets are point traces
 * through bsp_world_trace. The checks are independent of the library's
 * trees where they can be: where the box is (never in solid) and what
 * each bullet hits first are decided by brute force over the .map's
 * brushes (tests/support/brute*.c), the objects by their own geometry. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "brute.h"
#include "brute_sweep.h"
#include "bsphull.h"
#include "bsphull_compile.h"
#include "testutil.h"

#define WALK_MAX_SUBMODELS 64
#define WALK_MAX_FRAMES 1800
#define WALK_DT (1.0f / 60.0f)
#define WALK_DOOR_SPEED 100.0f /* func_door's default speed */
#define WALK_DOOR_LIP 8.0f     /* func_door's default lip */
#define WALK_BULLET_EVERY 6    /* frames between shots */
#define WALK_BULLET_RANGE 4096.0f
#define WALK_MAX_ENTRIES 32

static bsp_model *e1m1;       /* loaded from the .bsph image: the runtime alone */
static bsp_brute *brute;      /* the .map's brushes, for the independent checks */
static bsp_sweep_set sets[WALK_MAX_SUBMODELS]; /* point-hull brushes per submodel */
static int num_submodels;

static int setup(void **state)
{
    (void)state;
    size_t len;
    char *text = bsp_test_read_file("data/e1m1.map", &len);
    if (!text)
        return -1;
    bsp_error err;
    bsp_model *compiled = bsp_compile_map(text, len, NULL, &err);
    if (!compiled) {
        printf("e1m1: %s\n", err.message);
        free(text);
        return -1;
    }
    void *image = NULL;
    size_t size = bsp_model_to_memory(compiled, &image, &err);
    bsp_model_free(compiled);
    e1m1 = size ? bsp_model_from_memory(image, size, &err) : NULL;
    bsp_free(image);
    brute = bsp_brute_create(text, len);
    free(text);
    if (!e1m1 || !brute)
        return -1;
    num_submodels = bsp_model_get_info(e1m1).num_submodels;
    if (num_submodels > WALK_MAX_SUBMODELS || brute->num_submodels != num_submodels)
        return -1;
    for (int s = 0; s < num_submodels; s++) {
        bsp_sweep_set_init(&sets[s]);
        if (bsp_sweep_set_from_brute(brute, s, &sets[s]) < 0)
            return -1;
    }
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    for (int s = 0; s < num_submodels; s++)
        bsp_sweep_set_free(&sets[s]);
    bsp_brute_free(brute);
    bsp_model_free(e1m1);
    return 0;
}

/* ---- the game ------------------------------------------------------------------ */

/* A func_door (doors.qc): moves by its movedir times (size along it - lip)
 * at speed when fired, and stays open (this game never closes them; Quake
 * waits 3 s and returns). A door without a targetname is fired by its touch
 * field, its bounds grown by 60 60 8 (spawn_field). */
typedef struct walk_door {
    int submodel;
    float open[3];       /* offset when fully open */
    float travel;        /* |open| */
    float state;         /* 0 closed .. 1 open */
    int fired;
    const char *targetname;
    float field_lo[3], field_hi[3];
} walk_door;

/* Where the walk goes next: a point to reach (xy within 16 units), or
 * held until a door it names is fully open. */
typedef struct walk_waypoint {
    const char *name;
    float x, y;
    int wait_door;       /* submodel that must be open before going on, 0 none */
    int mode;            /* WALK_GO, or WALK_SINK for WALK_HOLD frames */
} walk_waypoint;

#define WALK_GO 0
#define WALK_SINK 1      /* no input: sinking in water */
#define WALK_HOLD 60

typedef struct walk_object {
    uint32_t id;
    int box;
    float c[3];          /* sphere centre or box centre */
    float r;             /* sphere radius */
    float half[3];       /* box half size */
} walk_object;

typedef struct walk_frame {
    float origin[3], velocity[3];
    int on_ground, water_level, stepped, waypoint;
} walk_frame;

typedef struct walk_entry {
    int frame, submodel;
} walk_entry;

typedef struct walk_run {
    walk_frame frames[WALK_MAX_FRAMES];
    int num_frames;
    int reached[32];     /* frame each waypoint was reached, -1 not */
    walk_entry entries[WALK_MAX_ENTRIES];
    int num_entries;
    int water_first[4];  /* first frame at each water level, -1 never */
    int bullets[4];      /* bullets by BSP_WORLD_HIT_* */
    int door_slides;     /* frames stopped by a door while sliding along it */
    int slide_door;      /* the first door slid along */
    int slides_kept;     /* of those, the velocity along it compared with the frame without it */
    float slide_face;    /* n . origin on the last of those frames */
    int touch_judged;    /* trigger overlaps compared with the brushes */
    int water_judged;    /* water levels compared with the brushes */
    int steps;           /* frames that climbed a step */
    float step_z[8];     /* z of the origin after each climb */
    int num_step_z;
    int button_frame;    /* frame the lift's button was pressed */
    int pool_frame;      /* first frame in the water */
} walk_run;

static const walk_waypoint path[] = {
    {"down the entrance ramp", 480, 100, 0, 0},
    {"onto the west ledge", 376, 300, 0, 0},
    {"up the ledge's step", 368, 500, 0, 0},
    {"off the ledge", 344, 548, 0, 0},
    {"through the sliding doors", 150, 596, 0, 0},
    {"onto the lift", 24, 590, 0, 0},
    {"at the lift's button", -60, 576, 3, 0},
    {"off the lift", -40, 720, 0, 0},
    {"the lower room", -56, 1000, 0, 0},
    {"into the pool", -56, 1212, 0, 0},
    {"under the bridge", 480, 1212, 0, 0},
    {"round the corner", 584, 1150, 0, 0},
    {"over the deep end", 584, 968, 0, 0},
    {"sinking", 584, 968, 0, WALK_SINK},
    {"to the foot of the steps", 680, 960, 0, WALK_GO},
    {"up the steps out of the pool", 900, 960, 0, WALK_GO},
};
#define WALK_PATH_LEN ((int)(sizeof path / sizeof path[0]))

static const walk_object objects[] = {
    {700, 1, {480, 640, 24}, 0, {16, 16, 32}},        /* a crate at the hall's north end */
    {701, 1, {-8, 936, -200}, 0, {16, 16, 32}},       /* a grunt's box where E1M1 puts one */
    {702, 0, {120, 900, -180}, 12, {0, 0, 0}},        /* a ball in the lower room */
};
#define WALK_NUM_OBJECTS ((int)(sizeof objects / sizeof objects[0]))

static const bsp_world_shape player_shape = {{-16, -16, -24}, {16, 16, 32}, 0};

static const char *walk_class(int submodel)
{
    return bsp_entity_value(e1m1, bsp_model_submodel_entity(e1m1, submodel), "classname");
}

static const char *walk_key(int submodel, const char *key)
{
    return bsp_entity_value(e1m1, bsp_model_submodel_entity(e1m1, submodel), key);
}

/* SetMovedir (subs.qc): angle -1 up, -2 down, else a yaw in degrees. */
static void walk_movedir(float angle, float dir[3])
{
    dir[0] = dir[1] = dir[2] = 0;
    if (angle == -1)
        dir[2] = 1;
    else if (angle == -2)
        dir[2] = -1;
    else if (fmodf(angle, 90) == 0) {
        int q = ((int)angle / 90) % 4;
        dir[0] = q == 0 ? 1.0f : q == 2 ? -1.0f : 0.0f;
        dir[1] = q == 1 ? 1.0f : q == 3 ? -1.0f : 0.0f;
    } else {
        dir[0] = (float)cos(angle * 3.14159265358979 / 180);
        dir[1] = (float)sin(angle * 3.14159265358979 / 180);
    }
}

static int walk_doors(walk_door *doors)
{
    int n = 0;
    for (int s = 1; s < num_submodels; s++) {
        const char *cls = walk_class(s);
        if (!cls || strcmp(cls, "func_door") != 0)
            continue;
        walk_door *d = &doors[n++];
        memset(d, 0, sizeof *d);
        d->submodel = s;
        const char *a = walk_key(s, "angle"), *l = walk_key(s, "lip");
        float dir[3], lo[3], hi[3], lip = l ? strtof(l, NULL) : WALK_DOOR_LIP;
        walk_movedir(a ? strtof(a, NULL) : 0, dir);
        assert_int_equal(bsp_model_submodel_bounds(e1m1, s, lo, hi), BSP_OK);
        float along = fabsf(dir[0]) * (hi[0] - lo[0]) + fabsf(dir[1]) * (hi[1] - lo[1]) +
                      fabsf(dir[2]) * (hi[2] - lo[2]) - lip;
        d->travel = along > 0 ? along : 0;
        for (int k = 0; k < 3; k++) {
            d->open[k] = dir[k] * d->travel;
            float grow = k < 2 ? 60.0f : 8.0f;
            d->field_lo[k] = lo[k] - grow;
            d->field_hi[k] = hi[k] + grow;
        }
        d->targetname = walk_key(s, "targetname");
    }
    return n;
}

static void walk_fire(walk_door *doors, int n, const char *target)
{
    for (int i = 0; i < n; i++)
        if (target && doors[i].targetname && strcmp(doors[i].targetname, target) == 0)
            doors[i].fired = 1;
}

static walk_door *walk_door_of(walk_door *doors, int n, int submodel)
{
    for (int i = 0; i < n; i++)
        if (doors[i].submodel == submodel)
            return &doors[i];
    return NULL;
}

static void walk_door_origin(const walk_door *d, float o[3])
{
    for (int k = 0; k < 3; k++)
        o[k] = d->open[k] * d->state;
}

/* The submodel's origin this frame (doors moved, everything else at 0). */
static void walk_sub_origin(walk_door *doors, int n, int s, float o[3])
{
    walk_door *d = walk_door_of(doors, n, s);
    o[0] = o[1] = o[2] = 0;
    if (d)
        walk_door_origin(d, o);
}

/* ---- independent checks ------------------------------------------------------------ */

/* The player box at p is clear of the level and the solid submodels by
 * the brushes themselves (boundaries within 0.01 are not judged). */
static void walk_check_free(walk_door *doors, int n, const bsp_world *w, const float p[3], int frame)
{
    const double mins[3] = {-16, -16, -24}, maxs[3] = {16, 16, 32};
    for (int s = 0; s < num_submodels; s++) {
        if (s > 0 && bsp_world_get_collision(w, s) != BSP_COLLIDE_SOLID)
            continue;
        float o[3];
        walk_sub_origin(doors, n, s, o);
        double q[3] = {p[0] - o[0], p[1] - o[1], p[2] - o[2]}, margin;
        int c = bsp_brute_contents(brute, s, mins, maxs, q, &margin);
        if (c == BSP_CONTENTS_SOLID && fabs(margin) >= 0.01)
            fail_msg("frame %d: the player at %.9g %.9g %.9g is in submodel %d by %g", frame, p[0], p[1], p[2],
                     s, margin);
    }
}

/* The triggers the world says the box at p touches are those whose
 * brushes the box overlaps (separating axes, tests/support/brute.c). */
static void walk_check_touch(const bsp_world *w, const float p[3], const int32_t *got, size_t n, int frame,
                             walk_run *run)
{
    const double mins[3] = {-16, -16, -24}, maxs[3] = {16, 16, 32}, q[3] = {p[0], p[1], p[2]};
    for (int s = 1; s < num_submodels; s++) {
        if (bsp_world_get_collision(w, s) != BSP_COLLIDE_TOUCH)
            continue;
        double margin;
        int inside = bsp_brute_contents(brute, s, mins, maxs, q, &margin) != BSP_CONTENTS_EMPTY;
        if (fabs(margin) < 0.01)
            continue;
        int listed = 0;
        for (size_t i = 0; i < n; i++)
            listed |= got[i] == s;
        if (listed != inside)
            fail_msg("frame %d: trigger %d %s by the world, %s by its brushes", frame, s,
                     listed ? "touched" : "not touched", inside ? "overlapped" : "not overlapped");
        run->touch_judged++;
    }
}

/* Water level from the brushes' contents one unit above the feet, at the
 * waist and at the eyes (SV_CheckWater). */
static void walk_check_water(const bsp_controller_def *def, const bsp_controller_state *st, int frame,
                             walk_run *run)
{
    const double zero[3] = {0, 0, 0};
    const double z[3] = {st->origin[2] + def->mins[2] + 1, st->origin[2] + 0.5 * (def->mins[2] + def->maxs[2]),
                         st->origin[2] + def->eye_height};
    int level = 0;
    for (int k = 0; k < 3; k++) {
        double q[3] = {st->origin[0], st->origin[1], z[k]}, margin;
        int c = bsp_brute_contents(brute, 0, zero, zero, q, &margin);
        if (fabs(margin) < 0.01)
            return;
        if (c != BSP_CONTENTS_WATER && c != BSP_CONTENTS_SLIME && c != BSP_CONTENTS_LAVA)
            break;
        level = k + 1;
    }
    if (level != st->water_level)
        fail_msg("frame %d: water level %d, the brushes say %d", frame, st->water_level, level);
    run->water_judged++;
}

/* Entry fraction of a segment into a sphere or box object, 2 when none. */
static double walk_object_hit(const walk_object *o, const double a[3], const double d[3])
{
    if (!o->box) {
        double m[3] = {a[0] - o->c[0], a[1] - o->c[1], a[2] - o->c[2]};
        double A = d[0] * d[0] + d[1] * d[1] + d[2] * d[2], B = m[0] * d[0] + m[1] * d[1] + m[2] * d[2];
        double C = m[0] * m[0] + m[1] * m[1] + m[2] * m[2] - (double)o->r * o->r;
        double disc = B * B - A * C;
        if (disc < 0)
            return 2;
        double t = (-B - sqrt(disc)) / A;
        return t >= 0 && t <= 1 ? t : 2;
    }
    double t0 = 0, t1 = 1;
    for (int k = 0; k < 3; k++) {
        double lo = o->c[k] - o->half[k], hi = o->c[k] + o->half[k];
        if (d[k] == 0) {
            if (a[k] < lo || a[k] > hi)
                return 2;
            continue;
        }
        double u = (lo - a[k]) / d[k], v = (hi - a[k]) / d[k];
        if (u > v) {
            double x = u;
            u = v;
            v = x;
        }
        t0 = u > t0 ? u : t0;
        t1 = v < t1 ? v : t1;
    }
    return t0 <= t1 ? t0 : 2;
}

/* A bullet from a to b: what the brute force says it hits first, checked
 * against the world trace. Returns the world's BSP_WORLD_HIT_*. */
static int walk_bullet(walk_door *doors, int n, const bsp_world *w, const float a[3], const float b[3], int frame)
{
    bsp_world_trace_result t = bsp_world_trace(w, a, b, 0, BSP_WORLD_NO_ID);
    assert_int_equal(t.trace.status, BSP_OK);
    assert_int_equal(t.trace.start_solid, 0);
    double da[3] = {a[0], a[1], a[2]}, d[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    double len = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    double best = 1, second = 1;
    int what = BSP_WORLD_HIT_NONE, sub = -1;
    uint32_t id = BSP_WORLD_NO_ID;
    for (int s = 0; s < num_submodels; s++) {
        if (s > 0 && bsp_world_get_collision(w, s) != BSP_COLLIDE_SOLID)
            continue;
        float o[3];
        walk_sub_origin(doors, n, s, o);
        double sa[3] = {da[0] - o[0], da[1] - o[1], da[2] - o[2]};
        double sb[3] = {sa[0] + d[0], sa[1] + d[1], sa[2] + d[2]};
        bsp_sweep_hit h = bsp_sweep_segment(&sets[s], sa, sb, BSP_BLOCK_DEFAULT, 0);
        if (!h.hit)
            continue;
        if (h.t < best) {
            second = best;
            best = h.t;
            what = s == 0 ? BSP_WORLD_HIT_STATIC : BSP_WORLD_HIT_SUBMODEL;
            sub = s;
        } else if (h.t < second)
            second = h.t;
    }
    for (int i = 0; i < WALK_NUM_OBJECTS; i++) {
        double h = walk_object_hit(&objects[i], da, d);
        if (h < best) {
            second = best;
            best = h;
            what = BSP_WORLD_HIT_OBJECT;
            sub = -1;
            id = objects[i].id;
        } else if (h < second)
            second = h;
    }
    /* two surfaces within a skin of each other: either may come first */
    if ((second - best) * len < 2 * BSP_SKIN_MAX)
        return t.hit;
    if (t.hit != what || t.submodel != sub || t.object_id != id)
        fail_msg("frame %d: bullet %.9g %.9g %.9g -> %.9g %.9g %.9g hit %d (submodel %d, object %u), "
                 "the brushes and objects say %d (submodel %d, object %u) at %.6f",
                 frame, a[0], a[1], a[2], b[0], b[1], b[2], t.hit, t.submodel, t.object_id, what, sub, id, best);
    /* where it stopped: before the surface found, within the skin of it
     * measured along the hit plane's normal (an object's surface is met
     * exactly) */
    double got = t.trace.fraction * len, want = best * len;
    const float *pn = t.trace.plane.normal;
    double cosine = what == BSP_WORLD_HIT_NONE ? 1 : fabs(d[0] * pn[0] + d[1] * pn[1] + d[2] * pn[2]) / len;
    if (!(got <= want + 1e-3 && (want - got) * cosine <= BSP_SKIN_MAX + 1e-3))
        fail_msg("frame %d: bullet stopped at %.6f, the surface is at %.6f", frame, got, want);
    return t.hit;
}

/* ---- the loop ------------------------------------------------------------------------ */

static void walk(walk_run *run)
{
    memset(run, 0, sizeof *run);
    for (int i = 0; i < 32; i++)
        run->reached[i] = -1;
    for (int i = 0; i < 4; i++)
        run->water_first[i] = -1;
    run->button_frame = run->pool_frame = -1;
    bsp_error err;
    bsp_world *w = bsp_world_create(e1m1, bsp_model_hull(e1m1, 0, 0), &err);
    if (!w)
        fail_msg("%s", err.message);
    walk_door doors[WALK_MAX_SUBMODELS];
    int nd = walk_doors(doors);

    int e = bsp_entity_find(e1m1, 0, "classname", "info_player_start");
    assert_true(e > 0);
    bsp_controller_state st;
    memset(&st, 0, sizeof st);
    assert_int_equal(sscanf(bsp_entity_value(e1m1, e, "origin"), "%f %f %f", &st.origin[0], &st.origin[1],
                            &st.origin[2]),
                     3);
    bsp_controller_def def = bsp_default_controller_def();
    int32_t touching[WALK_MAX_SUBMODELS], was[WALK_MAX_SUBMODELS];
    size_t num_was = 0;
    int wp = 0;
    float yaw = 1.5707963f;
    for (int f = 0; f < WALK_MAX_FRAMES && wp < WALK_PATH_LEN; f++) {
        /* this frame's world: doors where they are, every other submodel
         * at its place, the objects */
        bsp_world_begin_frame(w);
        for (int i = 0; i < nd; i++) {
            walk_door *d = &doors[i];
            if (d->fired && d->travel > 0) {
                float s = d->state + WALK_DOOR_SPEED * WALK_DT / d->travel;
                d->state = s > 1 ? 1 : s;
            }
        }
        for (int s = 1; s < num_submodels; s++) {
            float o[3];
            walk_sub_origin(doors, nd, s, o);
            assert_int_equal(bsp_world_set_submodel(w, s, o), BSP_OK);
        }
        for (int i = 0; i < WALK_NUM_OBJECTS; i++) {
            const walk_object *o = &objects[i];
            if (o->box) {
                const float lo[3] = {o->c[0] - o->half[0], o->c[1] - o->half[1], o->c[2] - o->half[2]};
                const float hi[3] = {o->c[0] + o->half[0], o->c[1] + o->half[1], o->c[2] + o->half[2]};
                assert_int_equal(bsp_world_insert_box(w, o->id, lo, hi), BSP_OK);
            } else
                assert_int_equal(bsp_world_insert(w, o->id, o->c, o->r), BSP_OK);
        }

        /* steering */
        const walk_waypoint *g = &path[wp];
        float dx = g->x - st.origin[0], dy = g->y - st.origin[1], dist = hypotf(dx, dy);
        bsp_controller_input in = {{0, 0, 0}, 0};
        if (g->mode == WALK_GO && dist > 1e-3f) {
            in.wish[0] = dx / dist * def.max_speed;
            in.wish[1] = dy / dist * def.max_speed;
            yaw = atan2f(dy, dx);
        }
        float prev[3];
        memcpy(prev, st.origin, sizeof prev);
        const bsp_controller_state before = st;
        bsp_controller_result r = bsp_controller_step(w, &def, &st, &in, WALK_DT);
        assert_int_equal(r.status, BSP_OK);
        assert_int_equal(r.stuck, 0);
        walk_check_free(doors, nd, w, st.origin, f);
        assert_int_equal(bsp_world_trace_shape(w, &player_shape, st.origin, st.origin, BSP_WORLD_NO_ID, NULL)
                             .trace.start_solid,
                         0);

        /* buttons fire their targets when touched (button_touch) */
        for (int k = 0; k < r.num_contacts; k++) {
            const bsp_world_contact *c = &r.contacts[k];
            if (c->hit != BSP_WORLD_HIT_SUBMODEL)
                continue;
            const char *cls = walk_class(c->submodel);
            if (cls && strcmp(cls, "func_button") == 0) {
                if (run->button_frame < 0)
                    run->button_frame = f;
                walk_fire(doors, nd, walk_key(c->submodel, "target"));
            }
            /* stopped by a door's face while sliding along it: pushing into
             * it, not moved into it, the velocity into it gone (the slide's
             * 1/1024 push-off aside), moving along it */
            if (cls && strcmp(cls, "func_door") == 0 && c->plane.normal[2] == 0) {
                const float *n = c->plane.normal;
                float wish_into = in.wish[0] * n[0] + in.wish[1] * n[1];
                float v_into = st.velocity[0] * n[0] + st.velocity[1] * n[1];
                float v_along = st.velocity[1] * n[0] - st.velocity[0] * n[1];
                float moved_into = (st.origin[0] - prev[0]) * n[0] + (st.origin[1] - prev[1]) * n[1];
                float moved_along = (st.origin[1] - prev[1]) * n[0] - (st.origin[0] - prev[0]) * n[1];
                if (wish_into < 0 && v_into >= 0 && v_into <= 0.1f && fabsf(v_along) > 10 &&
                    fabsf(moved_into) <= 1e-3f && moved_along * v_along > 0) {
                    if (run->door_slides++ == 0)
                        run->slide_door = c->submodel;
                    run->slide_face = n[0] * st.origin[0] + n[1] * st.origin[1];
                    /* the same frame without the door: the velocity along
                     * its face is the same, bit for bit */
                    float o[3], away[3] = {0, 0, 4096};
                    walk_sub_origin(doors, nd, c->submodel, o);
                    assert_int_equal(bsp_world_set_submodel(w, c->submodel, away), BSP_OK);
                    bsp_controller_state free_st = before;
                    assert_int_equal(bsp_controller_step(w, &def, &free_st, &in, WALK_DT).status, BSP_OK);
                    assert_int_equal(bsp_world_set_submodel(w, c->submodel, o), BSP_OK);
                    float free_along = free_st.velocity[1] * n[0] - free_st.velocity[0] * n[1];
                    if (free_along != v_along)
                        fail_msg("frame %d: along door %d %.9g, without it %.9g", f, c->submodel, v_along,
                                 free_along);
                    run->slides_kept++;
                }
            }
        }
        if (r.stepped) {
            if (run->num_step_z < 8)
                run->step_z[run->num_step_z++] = st.origin[2];
            run->steps++;
        }

        /* triggers: reported when entered; door fields fire their door */
        size_t cap = sizeof touching / sizeof touching[0];
        bsp_world_count tc = bsp_world_touch(w, &player_shape, st.origin, touching, cap);
        assert_int_equal(tc.status, BSP_OK);
        for (size_t i = 0; i < tc.written; i++) {
            int seen = 0;
            for (size_t j = 0; j < num_was; j++)
                seen |= was[j] == touching[i];
            if (!seen && run->num_entries < WALK_MAX_ENTRIES) {
                run->entries[run->num_entries].frame = f;
                run->entries[run->num_entries++].submodel = touching[i];
                walk_fire(doors, nd, walk_key(touching[i], "target"));
            }
        }
        walk_check_touch(w, st.origin, touching, tc.written, f, run);
        memcpy(was, touching, tc.written * sizeof *touching);
        num_was = tc.written;
        for (int i = 0; i < nd; i++) {
            walk_door *d = &doors[i];
            int in_field = 1;
            for (int k = 0; k < 3; k++)
                in_field &= st.origin[k] + player_shape.maxs[k] >= d->field_lo[k] &&
                            st.origin[k] + player_shape.mins[k] <= d->field_hi[k];
            if (!d->targetname && in_field)
                d->fired = 1;
        }

        /* a bullet from the eyes along the facing, level */
        if (f % WALK_BULLET_EVERY == 0) {
            const float a[3] = {st.origin[0], st.origin[1], st.origin[2] + def.eye_height};
            const float b[3] = {a[0] + WALK_BULLET_RANGE * cosf(yaw), a[1] + WALK_BULLET_RANGE * sinf(yaw), a[2]};
            run->bullets[walk_bullet(doors, nd, w, a, b, f)]++;
        }

        walk_check_water(&def, &st, f, run);
        if (st.water_level > 0 && run->pool_frame < 0)
            run->pool_frame = f;
        if (run->water_first[st.water_level] < 0)
            run->water_first[st.water_level] = f;
        walk_frame *fr = &run->frames[run->num_frames++];
        memcpy(fr->origin, st.origin, sizeof fr->origin);
        memcpy(fr->velocity, st.velocity, sizeof fr->velocity);
        fr->on_ground = st.on_ground;
        fr->water_level = st.water_level;
        fr->stepped = r.stepped;
        fr->waypoint = wp;

        /* on to the next waypoint */
        float ndx = g->x - st.origin[0], ndy = g->y - st.origin[1];
        int at = hypotf(ndx, ndy) < 16;
        if (g->wait_door) {
            walk_door *d = walk_door_of(doors, nd, g->wait_door);
            at = d && d->state >= 1;
        }
        if (g->mode != WALK_GO)
            at = f - run->reached[wp - 1] >= WALK_HOLD;
        if (at)
            run->reached[wp++] = f;
    }
    bsp_world_free(w);
}

static int walk_reached(const walk_run *run, const char *name)
{
    for (int i = 0; i < WALK_PATH_LEN; i++)
        if (strcmp(path[i].name, name) == 0)
            return run->reached[i];
    fail_msg("no waypoint %s", name);
    return -1;
}

static void test_walk_e1m1(void **state)
{
    (void)state;
    static walk_run run, again;
    walk(&run);
    for (int i = 0; i < WALK_PATH_LEN; i++) {
        const walk_frame *fr = &run.frames[run.reached[i] < 0 ? run.num_frames - 1 : run.reached[i]];
        printf("%-30s frame %4d at %9.3f %9.3f %9.3f water %d\n", path[i].name, run.reached[i], fr->origin[0],
               fr->origin[1], fr->origin[2], fr->water_level);
    }
    for (int i = 0; i < run.num_entries; i++)
        printf("entered trigger %d (%s) at frame %d\n", run.entries[i].submodel,
               walk_class(run.entries[i].submodel), run.entries[i].frame);
    printf("climbed %d steps to z", run.steps);
    for (int i = 0; i < run.num_step_z; i++)
        printf(" %.6f", run.step_z[i]);
    printf("\nwater level 1, 2, 3 first at frames %d %d %d; judged by the brushes on %d frames\n",
           run.water_first[1], run.water_first[2], run.water_first[3], run.water_judged);
    printf("bullets: level %d, door %d, object %d, nothing %d\n", run.bullets[BSP_WORLD_HIT_STATIC],
           run.bullets[BSP_WORLD_HIT_SUBMODEL], run.bullets[BSP_WORLD_HIT_OBJECT], run.bullets[BSP_WORLD_HIT_NONE]);
    printf("slid along door %d on %d frames (face at %.6f); button pressed at frame %d; %d frames; "
           "trigger overlaps judged %d\n",
           run.slide_door, run.door_slides, run.slide_face, run.button_frame, run.num_frames, run.touch_judged);

    /* every waypoint in order */
    for (int i = 0; i < WALK_PATH_LEN; i++) {
        if (run.reached[i] < 0)
            fail_msg("waypoint '%s' not reached", path[i].name);
        assert_true(i == 0 || run.reached[i] > run.reached[i - 1]);
    }
    /* down the ramp: on the hall's floor (z 0) */
    const walk_frame *hall = &run.frames[walk_reached(&run, "down the entrance ramp")];
    assert_true(hall->on_ground && hall->origin[2] >= 24 && hall->origin[2] <= 24 + BSP_SKIN_MAX);
    /* the ledge's two steps of 16, then the six of 16 out of the pool's
     * deep end (floor -368) to -272, each climbed by a step-up */
    assert_int_equal(run.steps, 8);
    assert_true(run.step_z[0] >= 16 + 24 && run.step_z[0] <= 16 + 24 + BSP_SKIN_MAX);
    assert_float_equal(run.step_z[1] - run.step_z[0], 16, 0);
    assert_true(run.step_z[2] >= -352 + 24 && run.step_z[2] <= -352 + 24 + BSP_SKIN_MAX);
    for (int i = 3; i < 8; i++)
        assert_float_equal(run.step_z[i] - run.step_z[i - 1], 16, 0);
    /* the two triggers on the way, each entered once, and every frame's
     * touch list agreeing with the brushes */
    assert_int_equal(run.num_entries, 2);
    assert_string_equal(walk_class(run.entries[0].submodel), "trigger_multiple");
    assert_true(run.entries[0].frame > walk_reached(&run, "onto the west ledge") &&
                run.entries[0].frame <= walk_reached(&run, "up the ledge's step"));
    assert_string_equal(walk_class(run.entries[1].submodel), "trigger_secret");
    assert_true(run.entries[1].frame > walk_reached(&run, "to the foot of the steps") &&
                run.entries[1].frame <= walk_reached(&run, "up the steps out of the pool"));
    assert_true(run.touch_judged > run.num_frames);
    /* the sliding doors: stopped at the face of one (x = 256, the box's
     * half width and the skin off it) while it opens, sliding along it */
    assert_string_equal(walk_class(run.slide_door), "func_door");
    assert_true(run.door_slides >= 8);
    assert_int_equal(run.slides_kept, run.door_slides);
    assert_true(run.slide_face >= 256 + 16 && run.slide_face <= 256 + 16 + BSP_SKIN_MAX);
    /* the button fired the lift, which carried the player down 232 units
     * (its height, 240, less the lip) to stand at -232 */
    assert_true(run.button_frame > walk_reached(&run, "onto the lift"));
    const walk_frame *down = &run.frames[walk_reached(&run, "at the lift's button")];
    assert_true(down->on_ground && down->origin[2] >= -232 + 24 && down->origin[2] <= -232 + 24 + BSP_SKIN_MAX);
    /* the pool: feet, waist, eyes in that order; the eyes only over the
     * deep end; dry again at the top of the steps */
    assert_true(run.water_first[1] > walk_reached(&run, "the lower room"));
    assert_true(run.water_first[1] <= run.water_first[2] && run.water_first[2] < run.water_first[3]);
    assert_true(run.water_first[3] > walk_reached(&run, "over the deep end"));
    assert_int_equal(run.frames[walk_reached(&run, "sinking")].water_level, 3);
    const walk_frame *out = &run.frames[walk_reached(&run, "up the steps out of the pool")];
    assert_true(out->on_ground && out->water_level == 0);
    assert_true(out->origin[2] >= -272 + 24 && out->origin[2] <= -272 + 24 + BSP_SKIN_MAX);
    assert_true(run.water_judged > run.num_frames / 2);
    /* bullets: the level, the doors and the objects each hit first somewhere */
    assert_true(run.bullets[BSP_WORLD_HIT_STATIC] > 0);
    assert_true(run.bullets[BSP_WORLD_HIT_SUBMODEL] > 0);
    assert_true(run.bullets[BSP_WORLD_HIT_OBJECT] > 0);
    /* the same path, bit for bit */
    walk(&again);
    assert_int_equal(again.num_frames, run.num_frames);
    assert_memory_equal(again.frames, run.frames, sizeof run.frames);
    assert_memory_equal(again.reached, run.reached, sizeof run.reached);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_walk_e1m1),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
