/* Every public function of include/bsphull.h and include/bsphull_compile.h
 * called with NULL and foreign handles and with NULL points and outputs
 * answers with its documented status or value, the same in every build
 * (make test builds this without NDEBUG, so an assert would abort). And the
 * assert hook: the library's own invariants go to bsp_set_assert_handler's
 * handler, by default logged and abort(). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "bsphull.h"
#include "bsphull_compile.h"
#include "mem.h"
#include "testutil.h"

static const float p0[3] = {0, 0, 0}, p1[3] = {10, 0, 0};

static bsp_model *room(void)
{
    bsp_model *m = bsp_test_compile_file("data/room.map");
    assert_non_null(m);
    return m;
}

static void assert_failed_trace(bsp_trace tr, const float *start)
{
    assert_int_equal(tr.status, BSP_ERR_ARGUMENT);
    assert_true(tr.fraction == 0.0f);
    const float zero[3] = {0, 0, 0};
    assert_memory_equal(tr.end, start ? start : zero, sizeof tr.end);
    assert_int_equal(tr.start_solid, 0);
    assert_int_equal(tr.all_solid, 0);
    assert_int_equal(tr.contents, BSP_CONTENTS_EMPTY);
}

/* The hulls a query must refuse: NULL, another model's, a copy of one of
 * its own, and a pointer into its hull table that is not a hull. */
typedef struct foreign {
    const bsp_hull *h[4];
    bsp_hull copy;
} foreign;

static void foreign_hulls(const bsp_model *m, const bsp_model *other, foreign *f)
{
    f->copy = *bsp_model_hull(m, 0, 0);
    f->h[0] = NULL;
    f->h[1] = bsp_model_hull(other, 0, 0);
    f->h[2] = &f->copy;
    f->h[3] = (const bsp_hull *)((const char *)bsp_model_hull(m, 0, 1) + 4);
}

static void test_model_functions(void **state)
{
    (void)state;
    bsp_error err;
    bsp_model *m = room(), *other = room();
    assert_non_null(bsp_status_name(-1));
    assert_string_equal(bsp_status_name(BSP_STATUS_COUNT), "BSP_ERR_UNKNOWN");
    bsp_set_allocator(NULL);

    assert_null(bsp_compile_map(NULL, 10, NULL, &err));
    assert_int_equal(err.status, BSP_ERR_ARGUMENT);
    assert_null(bsp_compile_map(NULL, 10, NULL, NULL));
    assert_int_equal(bsp_model_save(NULL, "/tmp/x.bsph", &err), BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_model_save(m, NULL, &err), BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_model_save(m, NULL, NULL), BSP_ERR_ARGUMENT);
    assert_null(bsp_model_load(NULL, &err));
    assert_int_equal(err.status, BSP_ERR_ARGUMENT);
    assert_null(bsp_model_load(NULL, NULL));
    assert_null(bsp_model_from_memory(NULL, 100, &err));
    assert_int_equal(err.status, BSP_ERR_ARGUMENT);
    void *out = (void *)&err;
    assert_int_equal(bsp_model_to_memory(NULL, &out, &err), 0);
    assert_null(out);
    assert_int_equal(err.status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_model_to_memory(m, NULL, &err), 0);
    assert_int_equal(err.status, BSP_ERR_ARGUMENT);
    bsp_model_free(NULL);
    bsp_free(NULL);

    bsp_model_info info = bsp_model_get_info(NULL);
    assert_int_equal(info.num_submodels, 0);
    assert_int_equal(info.num_nodes, 0);
    assert_true(info.bytes == 0);
    assert_null(bsp_model_planes(NULL));
    assert_null(bsp_model_nodes(NULL));
    float mins[3], maxs[3];
    assert_int_equal(bsp_model_submodel_bounds(NULL, 0, mins, maxs), BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_model_submodel_bounds(m, 0, NULL, maxs), BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_model_submodel_bounds(m, 0, mins, NULL), BSP_ERR_ARGUMENT);
    assert_null(bsp_model_hull(NULL, 0, 0));
    assert_null(bsp_model_hull_for_box(NULL, 0, p0, p0));
    assert_null(bsp_model_hull_for_box(m, 0, NULL, p0));
    assert_null(bsp_model_hull_for_box(m, 0, p0, NULL));

    /* entities */
    assert_int_equal(bsp_model_num_entities(NULL), 0);
    assert_null(bsp_entity_value(NULL, 0, "classname"));
    assert_null(bsp_entity_value(m, 0, NULL));
    assert_int_equal(bsp_entity_find(NULL, 0, "classname", "worldspawn"), -1);
    assert_int_equal(bsp_entity_find(m, 0, NULL, "worldspawn"), -1);
    assert_int_equal(bsp_entity_find(m, 0, "classname", NULL), -1);
    assert_int_equal(bsp_entity_num_pairs(NULL, 0), 0);
    const char *key = "x", *value = "y";
    assert_int_equal(bsp_entity_pair(NULL, 0, 0, &key, &value), BSP_ERR_RANGE);
    assert_null(key);
    assert_null(value);
    assert_int_equal(bsp_entity_pair(m, 0, 0, NULL, NULL), BSP_OK);
    assert_int_equal(bsp_entity_submodel(NULL, 0), -1);
    assert_int_equal(bsp_model_submodel_entity(NULL, 0), -1);
    assert_null(bsp_model_faces(NULL));
    /* options and hooks */
    assert_int_equal(bsp_move_check_options(NULL, NULL), BSP_OK);
    assert_int_equal(bsp_move_check_options(NULL, &err), BSP_OK);
    bsp_set_log(NULL, NULL);
    bsp_set_assert_handler(NULL, NULL);

    bsp_model_free(other);
    bsp_model_free(m);
}

static void test_query_functions(void **state)
{
    (void)state;
    bsp_model *m = room(), *other = room();
    const bsp_hull *h = bsp_model_hull(m, 0, 0);
    foreign f;
    foreign_hulls(m, other, &f);
    bsp_trace_options to = bsp_default_trace_options();
    bsp_move_options mo = bsp_default_move_options();
    const float vel[3] = {100, 0, 0};

    for (int k = 0; k < 4; k++) {
        const bsp_hull *bad = f.h[k];
        assert_int_equal(bsp_point_contents(m, bad, p0), BSP_CONTENTS_SOLID);
        int many[3] = {0, 0, 0};
        const float pts[9] = {0, 0, 64, 0, 0, 64, 0, 0, 64};
        bsp_point_contents_many(m, bad, pts, 3, many);
        for (int i = 0; i < 3; i++)
            assert_int_equal(many[i], BSP_CONTENTS_SOLID);
        assert_failed_trace(bsp_trace_line(m, bad, p0, p1), p0);
        assert_failed_trace(bsp_trace_line_ex(m, bad, p0, p1, &to), p0);
        bsp_trace batch[2];
        bsp_trace_line_many(m, bad, pts, pts + 3, 2, batch);
        assert_failed_trace(batch[0], pts);
        assert_failed_trace(batch[1], pts + 3);
        bsp_bisect_result b = bsp_bisect(m, bad, p0, p1, 8);
        assert_int_equal(b.status, BSP_ERR_ARGUMENT);
        assert_memory_equal(b.end, p0, sizeof b.end);
        bsp_move_result r = bsp_move(m, bad, p0, vel, 0.1f, &mo);
        assert_int_equal(r.status, BSP_ERR_ARGUMENT);
        assert_memory_equal(r.end, p0, sizeof r.end);
        assert_memory_equal(r.velocity, vel, sizeof r.velocity);
        bsp_error err;
        assert_null(bsp_world_create(m, bad, &err));
        assert_int_equal(err.status, BSP_ERR_ARGUMENT);
        assert_null(bsp_world_create(m, bad, NULL));
    }
    /* a NULL model with a real hull, NULL points and outputs */
    assert_int_equal(bsp_point_contents(NULL, h, p0), BSP_CONTENTS_SOLID);
    assert_int_equal(bsp_point_contents(m, h, NULL), BSP_CONTENTS_SOLID);
    int one = 0;
    bsp_point_contents_many(NULL, h, p0, 1, &one);
    assert_int_equal(one, BSP_CONTENTS_SOLID);
    one = 0;
    bsp_point_contents_many(m, h, NULL, 1, &one);
    assert_int_equal(one, BSP_CONTENTS_SOLID);
    bsp_point_contents_many(m, h, p0, 1, NULL);
    bsp_point_contents_many(m, h, NULL, 0, NULL);
    assert_failed_trace(bsp_trace_line(NULL, h, p0, p1), p0);
    assert_failed_trace(bsp_trace_line(m, h, NULL, p1), NULL);
    assert_failed_trace(bsp_trace_line(m, h, p0, NULL), p0);
    assert_failed_trace(bsp_trace_line_ex(NULL, h, p0, p1, NULL), p0);
    assert_failed_trace(bsp_trace_line_ex(m, h, NULL, p1, NULL), NULL);
    assert_failed_trace(bsp_trace_line_ex(m, h, p0, NULL, NULL), p0);
    const float bmin[3] = {-16, -16, -24}, bmax[3] = {16, 16, 32};
    assert_failed_trace(bsp_trace_box(NULL, 0, bmin, bmax, p0, p1), p0);
    assert_failed_trace(bsp_trace_box(m, 0, NULL, bmax, p0, p1), p0);
    assert_failed_trace(bsp_trace_box(m, 0, bmin, NULL, p0, p1), p0);
    assert_failed_trace(bsp_trace_box(m, 0, bmin, bmax, NULL, p1), NULL);
    assert_failed_trace(bsp_trace_box(m, 0, bmin, bmax, p0, NULL), p0);
    bsp_trace batch;
    bsp_trace_line_many(NULL, h, p0, p1, 1, &batch);
    assert_failed_trace(batch, p0);
    bsp_trace_line_many(m, h, NULL, p1, 1, &batch);
    assert_failed_trace(batch, NULL);
    bsp_trace_line_many(m, h, p0, NULL, 1, &batch);
    assert_failed_trace(batch, p0);
    bsp_trace_line_many(m, h, p0, p1, 1, NULL);
    bsp_trace_box_many(NULL, 0, bmin, bmax, p0, p1, 1, &batch);
    assert_failed_trace(batch, p0);
    bsp_trace_box_many(m, 0, NULL, bmax, p0, p1, 1, &batch);
    assert_failed_trace(batch, p0);
    bsp_trace_box_many(m, 0, bmin, bmax, NULL, p1, 1, &batch);
    assert_failed_trace(batch, NULL);
    bsp_trace_box_many(m, 0, bmin, bmax, p0, NULL, 1, &batch);
    assert_failed_trace(batch, p0);
    bsp_trace_box_many(m, 0, bmin, bmax, p0, p1, 1, NULL);
    assert_int_equal(bsp_bisect(NULL, h, p0, p1, 8).status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_bisect(m, h, NULL, p1, 8).status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_bisect(m, h, p0, NULL, 8).status, BSP_ERR_ARGUMENT);
    bsp_move_result r = bsp_move(NULL, h, p0, vel, 0.1f, NULL);
    assert_int_equal(r.status, BSP_ERR_ARGUMENT);
    assert_memory_equal(r.end, p0, sizeof r.end);
    r = bsp_move(m, h, NULL, vel, 0.1f, NULL);
    assert_int_equal(r.status, BSP_ERR_ARGUMENT);
    const float zero[3] = {0, 0, 0};
    assert_memory_equal(r.end, zero, sizeof r.end);
    assert_memory_equal(r.velocity, vel, sizeof r.velocity);
    r = bsp_move(m, h, p0, NULL, 0.1f, NULL);
    assert_int_equal(r.status, BSP_ERR_ARGUMENT);
    assert_memory_equal(r.end, p0, sizeof r.end);
    bsp_model_free(other);
    bsp_model_free(m);
}

static void test_world_functions(void **state)
{
    (void)state;
    bsp_model *m = room();
    const bsp_hull *h = bsp_model_hull(m, 0, 0);
    bsp_error err;
    assert_null(bsp_world_create(NULL, h, &err));
    assert_int_equal(err.status, BSP_ERR_ARGUMENT);
    assert_null(bsp_world_create(NULL, h, NULL));
    bsp_world *w = bsp_world_create(m, h, &err);
    assert_non_null(w);
    bsp_world_begin_frame(w);
    assert_int_equal(bsp_world_insert(w, 1, p0, 1.0f), BSP_OK);

    bsp_world_begin_frame(NULL);
    bsp_world_free(NULL);
    assert_int_equal(bsp_world_insert(NULL, 2, p0, 1.0f), BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_world_insert(w, 2, NULL, 1.0f), BSP_ERR_ARGUMENT);
    const uint32_t ids[1] = {3};
    const float radii[1] = {1.0f};
    size_t inserted = 7;
    assert_int_equal(bsp_world_insert_many(NULL, ids, p0, radii, 1, &inserted), BSP_ERR_ARGUMENT);
    assert_int_equal(inserted, 0);
    assert_int_equal(bsp_world_insert_many(w, NULL, p0, radii, 1, NULL), BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_world_insert_many(w, ids, NULL, radii, 1, NULL), BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_world_insert_many(w, ids, p0, NULL, 1, NULL), BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_world_insert_many(w, NULL, NULL, NULL, 0, NULL), BSP_OK);

    bsp_world_object o = bsp_world_get_object(NULL, 0);
    assert_int_equal(o.status, BSP_ERR_ARGUMENT);
    assert_int_equal(o.id, 0);
    assert_int_equal(bsp_world_get_object(w, 1).status, BSP_ERR_RANGE);
    bsp_world_info info = bsp_world_get_info(NULL);
    assert_true(info.num_objects == 0 && info.bytes == 0 && info.frame == 0);
    assert_true(bsp_world_get_info(w).num_objects == 1);

    bsp_world_pair pair;
    bsp_world_count c = bsp_world_pairs(NULL, &pair, 1);
    assert_true(c.status == BSP_ERR_ARGUMENT && c.total == 0 && c.written == 0);
    c = bsp_world_pairs(w, NULL, 1);
    assert_true(c.status == BSP_ERR_ARGUMENT && c.total == 0);
    assert_int_equal(bsp_world_pairs(w, NULL, 0).status, BSP_OK);
    uint32_t found[2];
    c = bsp_world_query_sphere(NULL, p0, 1.0f, found, 2);
    assert_true(c.status == BSP_ERR_ARGUMENT && c.total == 0);
    assert_int_equal(bsp_world_query_sphere(w, NULL, 1.0f, found, 2).status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_world_query_sphere(w, p0, 1.0f, NULL, 2).status, BSP_ERR_ARGUMENT);
    c = bsp_world_query_sphere(w, p0, 1.0f, NULL, 0);
    assert_true(c.status == BSP_OK && c.total == 1 && c.written == 0);

    assert_int_equal(bsp_world_set_submodel(NULL, 1, p0), BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_world_set_submodel(w, 1, NULL), BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_world_point_contents(NULL, p0), BSP_CONTENTS_SOLID);
    assert_int_equal(bsp_world_point_contents(w, NULL), BSP_CONTENTS_SOLID);

    bsp_world_trace_result t = bsp_world_trace(NULL, p0, p1, 0.0f, BSP_WORLD_NO_ID);
    assert_int_equal(t.trace.status, BSP_ERR_ARGUMENT);
    assert_int_equal(t.hit, BSP_WORLD_HIT_NONE);
    assert_int_equal(t.object_id, BSP_WORLD_NO_ID);
    assert_int_equal(bsp_world_trace(w, NULL, p1, 0.0f, BSP_WORLD_NO_ID).trace.status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_world_trace(w, p0, NULL, 0.0f, BSP_WORLD_NO_ID).trace.status, BSP_ERR_ARGUMENT);

    bsp_draw_item items[2];
    c = bsp_world_draw_order(NULL, p0, items, 2);
    assert_true(c.status == BSP_ERR_ARGUMENT && c.total == 0);
    assert_int_equal(bsp_world_draw_order(w, NULL, items, 2).status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_world_draw_order(w, p0, NULL, 2).status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_world_draw_order(w, p0, NULL, 0).status, BSP_OK);

    bsp_world_free(w);
    bsp_model_free(m);
}

static void test_face_functions(void **state)
{
    (void)state;
    bsp_model *m = room();
    size_t len;
    char *text = bsp_test_read_file("data/room.map", &len);
    assert_non_null(text);
    bsp_error err;
    assert_null(bsp_faces_build(NULL, text, len, &err));
    assert_int_equal(err.status, BSP_ERR_ARGUMENT);
    assert_null(bsp_faces_build(m, NULL, len, &err));
    assert_int_equal(err.status, BSP_ERR_ARGUMENT);
    assert_null(bsp_faces_build(NULL, text, len, NULL));
    size_t count = 99;
    assert_null(bsp_faces_in_leaf(NULL, 0, 0, &count));
    assert_int_equal(count, 0);
    assert_null(bsp_faces_in_leaf(NULL, 0, 0, NULL));
    bsp_face_set *s = bsp_faces_build(m, text, len, &err);
    assert_non_null(s);
    assert_true(s->num_faces > 0);
    const bsp_face *f = bsp_faces_in_leaf(s, 0, s->faces[0].leaf, &count);
    assert_true(f == &s->faces[0] && count > 0);
    /* without a count there is nowhere to say how many: none */
    assert_null(bsp_faces_in_leaf(s, 0, s->faces[0].leaf, NULL));
    bsp_faces_free(s);
    bsp_faces_free(NULL);
    free(text);
    bsp_model_free(m);
}

/* ---- the assert hook ---------------------------------------------------------------- */

static int hook_calls, hook_line;
static const char *hook_condition;

static void counting_handler(const char *condition, const char *file, int line, void *user)
{
    (void)file;
    hook_calls += *(int *)user;
    hook_condition = condition;
    hook_line = line;
}

static int fails_invariant(int x)
{
    if (!BSP_INVARIANT(x > 0))
        return -1;
    return x;
}

static void test_assert_handler(void **state)
{
    (void)state;
    int weight = 1;
    bsp_set_assert_handler(counting_handler, &weight);
    assert_int_equal(fails_invariant(5), 5);
    assert_int_equal(hook_calls, 0);
    /* a handler that returns: the caller takes its safe path */
    assert_int_equal(fails_invariant(0), -1);
    assert_int_equal(hook_calls, 1);
    assert_string_equal(hook_condition, "x > 0");
    assert_true(hook_line > 0);
    bsp_set_assert_handler(NULL, NULL);
    /* the default aborts */
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        signal(SIGABRT, SIG_DFL);
        fails_invariant(0);
        _exit(0);
    }
    int status;
    assert_int_equal(waitpid(pid, &status, 0), pid);
    assert_true(WIFSIGNALED(status) && WTERMSIG(status) == SIGABRT);
    assert_int_equal(hook_calls, 1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_model_functions),
        cmocka_unit_test(test_query_functions),
        cmocka_unit_test(test_world_functions),
        cmocka_unit_test(test_face_functions),
        cmocka_unit_test(test_assert_handler),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
