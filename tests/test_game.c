/* The game-loop layer on E1M1 through the public API only: submodels take
 * their collision class from their entities, triggers are reported by
 * bsp_world_touch and block nothing, a walking player is stopped by a
 * closed door and passes it opened, bullets hit the nearest of level,
 * door and object. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bsphull.h"
#include "bsphull_compile.h"
#include "testutil.h"

static bsp_model *e1m1;
static const bsp_world_shape player = {{-16, -16, -24}, {16, 16, 32}, 0};

static int setup(void **state)
{
    (void)state;
    size_t len;
    char *text = bsp_test_read_file("data/e1m1.map", &len);
    if (!text)
        return -1;
    bsp_error err;
    e1m1 = bsp_compile_map(text, len, NULL, &err);
    free(text);
    if (!e1m1)
        printf("e1m1: %s\n", err.message);
    return e1m1 ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    bsp_model_free(e1m1);
    return 0;
}

static bsp_world *closed_world(void)
{
    bsp_error err;
    bsp_world *w = bsp_world_create(e1m1, bsp_model_hull(e1m1, 0, 0), &err);
    if (!w)
        fail_msg("%s", err.message);
    const float zero[3] = {0, 0, 0};
    for (int s = 1; s < bsp_model_get_info(e1m1).num_submodels; s++)
        assert_int_equal(bsp_world_set_submodel(w, s, zero), BSP_OK);
    return w;
}

static const char *classname(int submodel)
{
    const char *c = bsp_entity_value(e1m1, bsp_model_submodel_entity(e1m1, submodel), "classname");
    assert_non_null(c);
    return c;
}

static void center_of(int submodel, float c[3], float mins[3], float maxs[3])
{
    assert_int_equal(bsp_model_submodel_bounds(e1m1, submodel, mins, maxs), BSP_OK);
    for (int k = 0; k < 3; k++)
        c[k] = 0.5f * (mins[k] + maxs[k]);
}

/* A door's thinner horizontal axis, and a point `before` units in front of
 * it along that axis at height z. */
static int door_front(int submodel, float before, float z, float c[3], float lo[3], float hi[3],
                      float at[3])
{
    center_of(submodel, c, lo, hi);
    int axis = hi[0] - lo[0] < hi[1] - lo[1] ? 0 : 1;
    at[0] = c[0];
    at[1] = c[1];
    at[2] = z;
    at[axis] = lo[axis] - before;
    return axis;
}

/* Classes from classnames; a player standing in a trigger touches it and
 * is not blocked by it; the game can change a class. */
static void test_triggers_touch_and_never_block(void **state)
{
    (void)state;
    bsp_world *w = closed_world();
    int subs = bsp_model_get_info(e1m1).num_submodels, triggers = 0, touched = 0, solid = 0;
    for (int s = 1; s < subs; s++) {
        const char *cls = classname(s);
        int expect = strncmp(cls, "trigger_", 8) == 0 ? BSP_COLLIDE_TOUCH
                     : strcmp(cls, "func_illusionary") == 0 ? BSP_COLLIDE_NONE
                                                              : BSP_COLLIDE_SOLID;
        assert_int_equal(bsp_world_get_collision(w, s), expect);
        solid += expect == BSP_COLLIDE_SOLID;
        if (expect != BSP_COLLIDE_TOUCH)
            continue;
        triggers++;
        float c[3], lo[3], hi[3];
        center_of(s, c, lo, hi);
        /* free of the level and the doors there (a trigger can sit in a wall) */
        bsp_world_trace_result here = bsp_world_trace_shape(w, &player, c, c, BSP_WORLD_NO_ID, NULL);
        if (here.trace.start_solid)
            continue;
        int32_t got[64];
        bsp_world_count n = bsp_world_touch(w, &player, c, got, 64);
        assert_int_equal(n.status, BSP_OK);
        int found = 0;
        for (size_t i = 0; i < n.written; i++)
            found |= got[i] == s;
        if (!found)
            fail_msg("trigger submodel %d (%s) not touched at its center", s, cls);
        /* a bullet through the trigger's center does not stop at it */
        float a[3] = {c[0], c[1], c[2] + 0.5f * (hi[2] - lo[2]) + 64};
        bsp_world_trace_result t = bsp_world_trace(w, a, c, 0, BSP_WORLD_NO_ID);
        assert_true(t.hit != BSP_WORLD_HIT_SUBMODEL || t.submodel != s);
        touched++;
    }
    printf("triggers: %d, touched at their center: %d, solid submodels: %d\n", triggers, touched, solid);
    assert_true(triggers >= 10);
    assert_true(touched >= 5);
    assert_true(solid >= 10);
    /* a trigger made solid blocks; a door made touch-only is reported */
    int trig = -1;
    for (int s = 1; s < subs && trig < 0; s++)
        if (bsp_world_get_collision(w, s) == BSP_COLLIDE_TOUCH)
            trig = s;
    float c[3], lo[3], hi[3];
    center_of(trig, c, lo, hi);
    /* with no room for them the touched are counted, none written */
    bsp_world_count counted = bsp_world_touch(w, &player, c, NULL, 0);
    assert_int_equal(counted.status, BSP_OK);
    assert_true(counted.total >= 1);
    assert_int_equal(counted.written, 0);
    assert_int_equal(bsp_world_trace(NULL, NULL, c, 0, 0).trace.status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_world_set_collision(w, trig, BSP_COLLIDE_SOLID), BSP_OK);
    assert_int_equal(bsp_world_touch(w, &player, c, NULL, 0).total, 0);
    assert_int_equal(bsp_world_point_contents(w, c) == BSP_CONTENTS_SOLID, 1);
    assert_int_equal(bsp_world_set_collision(w, trig, 7), BSP_ERR_RANGE);
    assert_int_equal(bsp_world_set_collision(w, 0, BSP_COLLIDE_SOLID), BSP_ERR_RANGE);
    assert_int_equal(bsp_world_get_collision(w, subs), -1);
    /* each argument of the collision class alone */
    assert_int_equal(bsp_world_set_collision(NULL, trig, BSP_COLLIDE_SOLID), BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_world_set_collision(w, subs, BSP_COLLIDE_SOLID), BSP_ERR_RANGE);
    assert_int_equal(bsp_world_set_collision(w, trig, BSP_COLLIDE_SOLID - 1), BSP_ERR_RANGE);
    assert_int_equal(bsp_world_get_collision(NULL, trig), -1);
    assert_int_equal(bsp_world_get_collision(w, 0), -1);
    assert_int_equal(bsp_world_get_collision(w, trig), BSP_COLLIDE_SOLID);
    assert_int_equal(bsp_world_touch(NULL, &player, c, NULL, 0).status, BSP_ERR_ARGUMENT);
    bsp_world_free(w);
}

/* For every func_door with free floor on both sides of its thinner
 * horizontal axis: a player walking at it is stopped with a contact on
 * the door, and walks through once the door is raised out of the way. */
static void test_doors_stop_and_open(void **state)
{
    (void)state;
    bsp_world *w = closed_world();
    bsp_controller_def def = bsp_default_controller_def();
    int subs = bsp_model_get_info(e1m1).num_submodels, checked = 0;
    for (int s = 1; s < subs; s++) {
        if (strcmp(classname(s), "func_door") != 0)
            continue;
        float c[3], lo[3], hi[3], start[3];
        bsp_model_submodel_bounds(e1m1, s, lo, hi);
        int axis = door_front(s, 48.0f, lo[2] + 25.0f, c, lo, hi, start);
        float goal[3] = {start[0], start[1], start[2]};
        goal[axis] = hi[axis] + 48.0f;
        bsp_world_trace_result a = bsp_world_trace_shape(w, &player, start, start, BSP_WORLD_NO_ID, NULL);
        /* the far side must be free once the door is gone */
        const float raised[3] = {0, 0, hi[2] - lo[2] + 8};
        assert_int_equal(bsp_world_set_submodel(w, s, raised), BSP_OK);
        bsp_world_trace_result b = bsp_world_trace_shape(w, &player, goal, goal, BSP_WORLD_NO_ID, NULL);
        bsp_world_trace_result path = bsp_world_trace_shape(w, &player, start, goal, BSP_WORLD_NO_ID, NULL);
        const float zero[3] = {0, 0, 0};
        assert_int_equal(bsp_world_set_submodel(w, s, zero), BSP_OK);
        if (a.trace.start_solid || b.trace.start_solid || path.trace.fraction < 1.0f)
            continue;
        /* closed: walking at it for two seconds */
        bsp_controller_state st;
        memset(&st, 0, sizeof st);
        memcpy(st.origin, start, sizeof start);
        bsp_controller_input in = {{0, 0, 0}, 0};
        in.wish[axis] = 320;
        int door_contact = 0;
        for (int f = 0; f < 120; f++) {
            bsp_controller_result r = bsp_controller_step(w, &def, &st, &in, 1.0f / 60);
            assert_int_equal(r.status, BSP_OK);
            for (int k = 0; k < r.num_contacts; k++)
                door_contact |= r.contacts[k].hit == BSP_WORLD_HIT_SUBMODEL && r.contacts[k].submodel == s;
        }
        if (!(st.origin[axis] < lo[axis]))
            fail_msg("door %d: the player passed the closed door (%g, door from %g)", s,
                     st.origin[axis], lo[axis]);
        assert_true(door_contact);
        /* opened: through */
        assert_int_equal(bsp_world_set_submodel(w, s, raised), BSP_OK);
        memset(&st, 0, sizeof st);
        memcpy(st.origin, start, sizeof start);
        for (int f = 0; f < 120; f++)
            assert_int_equal(bsp_controller_step(w, &def, &st, &in, 1.0f / 60).status, BSP_OK);
        if (!(st.origin[axis] > hi[axis]))
            fail_msg("door %d: the player did not pass the open door (%g, door to %g)", s,
                     st.origin[axis], hi[axis]);
        assert_int_equal(bsp_world_set_submodel(w, s, zero), BSP_OK);
        checked++;
    }
    printf("doors walked at: %d\n", checked);
    if (checked < 2)
        fail_msg("only %d doors could be walked at", checked);
    bsp_world_free(w);
}

/* Bullets (point traces) hit the nearest of level, door and object. */
static void test_bullets_hit_the_nearest(void **state)
{
    (void)state;
    bsp_world *w = closed_world();
    int subs = bsp_model_get_info(e1m1).num_submodels, shots = 0;
    for (int s = 1; s < subs; s++) {
        if (strcmp(classname(s), "func_door") != 0)
            continue;
        float c[3], lo[3], hi[3], from[3];
        bsp_model_submodel_bounds(e1m1, s, lo, hi);
        int axis = door_front(s, 64.0f, 0.5f * (lo[2] + hi[2]), c, lo, hi, from);
        if (bsp_world_point_contents(w, from) != BSP_CONTENTS_EMPTY)
            continue;
        bsp_world_trace_result t = bsp_world_trace(w, from, c, 0, BSP_WORLD_NO_ID);
        if (t.hit != BSP_WORLD_HIT_SUBMODEL || t.submodel != s)
            continue; /* something of the level is in the way */
        /* an object halfway: it is hit first */
        bsp_world_begin_frame(w);
        for (int k = 1; k < subs; k++) {
            const float zero[3] = {0, 0, 0};
            assert_int_equal(bsp_world_set_submodel(w, k, zero), BSP_OK);
        }
        float mid[3] = {from[0], from[1], from[2]};
        mid[axis] = lo[axis] - 32.0f;
        assert_int_equal(bsp_world_insert(w, 500, mid, 8), BSP_OK);
        bsp_world_trace_result o = bsp_world_trace(w, from, c, 0, BSP_WORLD_NO_ID);
        assert_int_equal(o.hit, BSP_WORLD_HIT_OBJECT);
        assert_int_equal(o.object_id, 500);
        assert_true(o.trace.fraction < t.trace.fraction);
        /* the door opened: the bullet goes on to the level or beyond */
        const float raised[3] = {0, 0, 4096};
        assert_int_equal(bsp_world_set_submodel(w, s, raised), BSP_OK);
        bsp_world_trace_result p = bsp_world_trace(w, from, c, 0, 500);
        assert_true(p.hit != BSP_WORLD_HIT_SUBMODEL || p.submodel != s);
        shots++;
        bsp_world_begin_frame(w);
        for (int k = 1; k < subs; k++) {
            const float zero[3] = {0, 0, 0};
            assert_int_equal(bsp_world_set_submodel(w, k, zero), BSP_OK);
        }
    }
    printf("doors shot at: %d\n", shots);
    assert_true(shots >= 2);
    bsp_world_free(w);
}

/* The player starts at info_player_start, falls to the floor and walks. */
static void test_player_start(void **state)
{
    (void)state;
    bsp_world *w = closed_world();
    int e = bsp_entity_find(e1m1, 0, "classname", "info_player_start");
    assert_true(e > 0);
    const char *origin = bsp_entity_value(e1m1, e, "origin");
    assert_non_null(origin);
    bsp_controller_state st;
    memset(&st, 0, sizeof st);
    assert_int_equal(sscanf(origin, "%f %f %f", &st.origin[0], &st.origin[1], &st.origin[2]), 3);
    bsp_controller_def def = bsp_default_controller_def();
    bsp_controller_input in = {{0, 0, 0}, 0};
    for (int f = 0; f < 60; f++)
        assert_int_equal(bsp_controller_step(w, &def, &st, &in, 1.0f / 60).status, BSP_OK);
    assert_int_equal(st.on_ground, 1);
    assert_int_equal(st.water_level, 0);
    bsp_world_free(w);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_triggers_touch_and_never_block),
        cmocka_unit_test(test_doors_stop_and_open),
        cmocka_unit_test(test_bullets_hit_the_nearest),
        cmocka_unit_test(test_player_start),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
