/* Demo playback files (demo/playback.c): exact round trip, every
 * truncation and corrupt field refused with DEMO_ERR_PLAYBACK. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "util.h"
#include "playback.h"
#include "testutil.h"

#define SEED 20240605u

/* A playback of random frames with a few events each. */
static void make_playback(playback *pb, uint64_t seed, uint32_t frames, uint32_t balls,
                          uint32_t movers)
{
    bsp_test_rng rng;
    bsp_test_rng_seed(&rng, seed);
    bsp_error err;
    assert_int_equal(playback_init(pb, 60, balls, movers, 8.0f, &err), BSP_OK);
    float *state = malloc(sizeof(float) * balls * 6);
    float mv[3 * 4];
    playback_event ev[5];
    assert_true(movers <= 4);
    for (uint32_t f = 0; f < frames; f++) {
        for (uint32_t i = 0; i < balls * 6; i++)
            state[i] = (float)bsp_test_rng_uniform(&rng, -700, 700);
        for (uint32_t i = 0; i < movers * 3; i++)
            mv[i] = (float)bsp_test_rng_uniform(&rng, -10, 130);
        uint32_t n = (uint32_t)bsp_test_rng_int(&rng, 0, 5);
        for (uint32_t e = 0; e < n; e++) {
            ev[e].a = bsp_test_rng_int(&rng, 0, (int)balls - 1);
            int kind = bsp_test_rng_int(&rng, 0, 2);
            if (kind == 0 && balls > 1)
                ev[e].b = (ev[e].a + 1) % (int)balls;
            else if (kind == 1 && movers > 0)
                ev[e].b = PLAYBACK_HIT_MOVER - bsp_test_rng_int(&rng, 0, (int)movers - 1);
            else
                ev[e].b = PLAYBACK_HIT_WORLD;
            for (int k = 0; k < 3; k++)
                ev[e].point[k] = (float)bsp_test_rng_uniform(&rng, -700, 700);
            ev[e].speed = (float)bsp_test_rng_uniform(&rng, 0, 900);
        }
        assert_int_equal(playback_append(pb, state, movers ? mv : NULL, ev, n, &err), BSP_OK);
    }
    free(state);
}

static void assert_same_playback(const playback *a, const playback *b)
{
    assert_int_equal(a->frame_rate, b->frame_rate);
    assert_int_equal(a->num_frames, b->num_frames);
    assert_int_equal(a->num_balls, b->num_balls);
    assert_int_equal(a->num_movers, b->num_movers);
    assert_int_equal(a->num_events, b->num_events);
    assert_memory_equal(&a->ball_radius, &b->ball_radius, sizeof(float));
    if (a->num_frames) {
        assert_memory_equal(a->balls, b->balls, sizeof(float) * 6 * a->num_balls * a->num_frames);
        if (a->num_movers)
            assert_memory_equal(a->movers, b->movers, sizeof(float) * 3 * a->num_movers * a->num_frames);
    }
    assert_memory_equal(a->first_event, b->first_event, sizeof(uint32_t) * (a->num_frames + 1));
    if (a->num_events)
        assert_memory_equal(a->events, b->events, sizeof(playback_event) * a->num_events);
}

/* Refuses `data` with DEMO_ERR_PLAYBACK and a message containing `word`. */
static void assert_refused(const unsigned char *data, size_t size, const char *word)
{
    playback pb;
    bsp_error err;
    int st = playback_decode(data, size, &pb, &err);
    if (st != DEMO_ERR_PLAYBACK || strstr(err.message, word) == NULL)
        fail_msg("size %zu: status %s, message \"%s\"; expected DEMO_ERR_PLAYBACK with \"%s\"", size,
                 demo_status_name(st), st ? err.message : "", word);
    assert_int_equal(pb.num_frames, 0);
    assert_null(pb.balls);
    assert_null(pb.events);
}

static void put_u32(unsigned char *p, uint32_t v)
{
    for (int i = 0; i < 4; i++)
        p[i] = (unsigned char)(v >> (8 * i));
}

static uint32_t get_u32(const unsigned char *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static void put_f32(unsigned char *p, float f)
{
    uint32_t v;
    memcpy(&v, &f, 4);
    put_u32(p, v);
}

/* Recomputes the header checksum after an edit of the body, so that the
 * check that should fire is the one after the checksum. */
static void fix_checksum(unsigned char *data, size_t size)
{
    uint32_t h = 2166136261u;
    for (size_t i = PLAYBACK_HEADER_SIZE; i < size; i++) {
        h ^= data[i];
        h *= 16777619u;
    }
    put_u32(data + 40, h);
}

static void test_round_trip_is_exact(void **state)
{
    (void)state;
    bsp_test_counter_reset();
    bsp_test_counter_install();
    for (uint32_t movers = 0; movers <= 2; movers++) {
        playback a, b;
        make_playback(&a, SEED + movers, 37, 5, movers);
        unsigned char *img, *img2;
        size_t size, size2;
        bsp_error err;
        assert_int_equal(playback_encode(&a, &img, &size, &err), BSP_OK);
        assert_int_equal(playback_decode(img, size, &b, &err), BSP_OK);
        assert_same_playback(&a, &b);
        assert_int_equal(playback_encode(&b, &img2, &size2, &err), BSP_OK);
        assert_int_equal(size, size2);
        assert_memory_equal(img, img2, size);
        size_t expect = PLAYBACK_HEADER_SIZE + 37 * (8 + 12 * movers + 24 * 5) +
                        (size_t)a.num_events * PLAYBACK_EVENT_SIZE;
        assert_int_equal(size, expect);
        assert_memory_equal(img, "BSPPLAY", 8);
        assert_int_equal(get_u32(img + 8), PLAYBACK_VERSION);
        assert_int_equal(get_u32(img + 20), 37);
        assert_int_equal(get_u32(img + 24), 5);
        free(img);
        free(img2);
        playback_free(&a);
        playback_free(&b);
    }
    assert_int_equal(bsp_test_counter_live_bytes(), 0);
    bsp_set_allocator(NULL);
}

static void test_empty_playback_round_trips(void **state)
{
    (void)state;
    playback a, b;
    bsp_error err;
    assert_int_equal(playback_init(&a, 30, 1, 0, 0.5f, &err), BSP_OK);
    unsigned char *img;
    size_t size;
    assert_int_equal(playback_encode(&a, &img, &size, &err), BSP_OK);
    assert_int_equal(size, PLAYBACK_HEADER_SIZE);
    assert_int_equal(playback_decode(img, size, &b, &err), BSP_OK);
    assert_same_playback(&a, &b);
    free(img);
    playback_free(&a);
    playback_free(&b);
}

static char *make_temp_dir(void)
{
    char *dir = malloc(64);
    snprintf(dir, 64, "/tmp/bsphull-playback-XXXXXX");
    assert_non_null(mkdtemp(dir));
    return dir;
}

static int count_entries(const char *dir)
{
    DIR *d = opendir(dir);
    assert_non_null(d);
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)) != NULL)
        if (strcmp(e->d_name, ".") && strcmp(e->d_name, ".."))
            n++;
    closedir(d);
    return n;
}

static void test_file_round_trip_and_atomic_save(void **state)
{
    (void)state;
    char *dir = make_temp_dir();
    char path[128];
    snprintf(path, sizeof path, "%s/run.bsplay", dir);
    playback a, b;
    bsp_error err;
    make_playback(&a, SEED, 20, 3, 1);
    assert_int_equal(playback_save(&a, path, &err), BSP_OK);
    assert_int_equal(count_entries(dir), 1); /* no temporary left */
    assert_int_equal(playback_load(path, &b, &err), BSP_OK);
    assert_same_playback(&a, &b);
    playback_free(&b);

    /* a failing save leaves the old file as it was */
    size_t before_len;
    char *before = bsp_test_read_file(path, &before_len);
    assert_non_null(before);
    char bad[160];
    snprintf(bad, sizeof bad, "%s/no-such-dir/run.bsplay", dir);
    assert_int_equal(playback_save(&a, bad, &err), BSP_ERR_IO);
    assert_non_null(strstr(err.message, "no-such-dir"));
    assert_int_equal(count_entries(dir), 1);
    size_t after_len;
    char *after = bsp_test_read_file(path, &after_len);
    assert_int_equal(before_len, after_len);
    assert_memory_equal(before, after, before_len);
    free(before);
    free(after);

    assert_int_equal(playback_load(bad, &b, &err), BSP_ERR_IO);
    assert_non_null(strstr(err.message, "cannot open"));

    /* a corrupt file's message names the file */
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    fputs("not a playback file at all, but long enough for the header....", f);
    fclose(f);
    assert_int_equal(playback_load(path, &b, &err), DEMO_ERR_PLAYBACK);
    assert_non_null(strstr(err.message, path));
    assert_non_null(strstr(err.message, "bad magic"));

    playback_free(&a);
    unlink(path);
    rmdir(dir);
    free(dir);
}

static void test_every_truncation_is_refused(void **state)
{
    (void)state;
    playback a;
    make_playback(&a, SEED, 6, 3, 1);
    unsigned char *img;
    size_t size;
    bsp_error err;
    assert_int_equal(playback_encode(&a, &img, &size, &err), BSP_OK);
    assert_true(a.num_events > 0);
    for (size_t len = 0; len < size; len++)
        assert_refused(img, len, "truncated");
    /* and one byte more is refused too */
    unsigned char *longer = malloc(size + 1);
    memcpy(longer, img, size);
    longer[size] = 0;
    assert_refused(longer, size + 1, "trailing");
    free(longer);
    free(img);
    playback_free(&a);
}

static void test_corrupt_header_fields_are_refused(void **state)
{
    (void)state;
    playback a;
    make_playback(&a, SEED, 4, 2, 1);
    unsigned char *img;
    size_t size;
    bsp_error err;
    assert_int_equal(playback_encode(&a, &img, &size, &err), BSP_OK);
    unsigned char *c = malloc(size);
    struct {
        size_t offset;
        uint32_t value;
        const char *word;
    } cases[] = {
        {0, 0x41414141u, "magic"},       {8, 2, "version"},           {8, 0, "version"},
        {12, 44, "header size"},         {16, 0, "frame rate"},       {16, 1001, "frame rate"},
        {20, PLAYBACK_MAX_FRAMES + 1, "frame count"},             {20, 5, "truncated"},
        {20, 3, "trailing"},             {24, 0, "ball count"},       {24, 100000, "ball count"},
        {24, 3, "truncated"},            {28, 65, "mover count"},     {28, 2, "truncated"},
        {36, a.num_events + 1, "truncated"},                          {40, 0, "checksum"},
        {44, 1, "reserved"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        memcpy(c, img, size);
        put_u32(c + cases[i].offset, cases[i].value);
        assert_refused(c, size, cases[i].word);
    }
    const float radii[] = {0.0f, -1.0f, NAN, INFINITY};
    for (size_t i = 0; i < 4; i++) {
        memcpy(c, img, size);
        put_f32(c + 32, radii[i]);
        assert_refused(c, size, "radius");
    }
    free(c);
    free(img);
    playback_free(&a);
}

static void test_corrupt_frames_are_refused(void **state)
{
    (void)state;
    /* two balls, one mover, one frame per case with a known event */
    playback a;
    bsp_error err;
    assert_int_equal(playback_init(&a, 60, 2, 1, 8.0f, &err), BSP_OK);
    float balls[12] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};
    float mover[3] = {0, 0, 64};
    playback_event ev = {0, 1, {1, 2, 3}, 50};
    assert_int_equal(playback_append(&a, balls, mover, &ev, 1, &err), BSP_OK);
    assert_int_equal(playback_append(&a, balls, mover, NULL, 0, &err), BSP_OK);
    unsigned char *img;
    size_t size;
    assert_int_equal(playback_encode(&a, &img, &size, &err), BSP_OK);
    const size_t f0 = PLAYBACK_HEADER_SIZE;
    const size_t mover0 = f0 + 8, ball0 = mover0 + 12, event0 = ball0 + 48;
    const size_t f1 = event0 + PLAYBACK_EVENT_SIZE;
    unsigned char *c = malloc(size);
    struct {
        size_t offset;
        uint32_t value;
        const char *word;
    } cases[] = {
        {f0, 1, "frame 0 is numbered 1"},
        {f1, 7, "frame 1 is numbered 7"},
        {f0 + 4, 2, "more than the header's remaining"},
        {f0 + 4, 0, "frame 1 is numbered 0"}, /* frame 1 read from the event */
        {event0, 2, "ball 2 out of range"},
        {event0, (uint32_t)-1, "ball -1 out of range"},
        {event0 + 4, 0, "other side 0"}, /* a ball hitting itself */
        {event0 + 4, 2, "other side 2"},
        {event0 + 4, (uint32_t)-3, "other side -3"}, /* mover 1 of 1 */
        {event0 + 4, (uint32_t)-100, "other side -100"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        memcpy(c, img, size);
        put_u32(c + cases[i].offset, cases[i].value);
        fix_checksum(c, size);
        assert_refused(c, size, cases[i].word);
    }
    /* a world hit and a mover hit are fine */
    memcpy(c, img, size);
    put_u32(c + event0 + 4, (uint32_t)PLAYBACK_HIT_WORLD);
    fix_checksum(c, size);
    playback b;
    assert_int_equal(playback_decode(c, size, &b, &err), BSP_OK);
    assert_int_equal(b.events[0].b, PLAYBACK_HIT_WORLD);
    playback_free(&b);
    put_u32(c + event0 + 4, (uint32_t)PLAYBACK_HIT_MOVER);
    fix_checksum(c, size);
    assert_int_equal(playback_decode(c, size, &b, &err), BSP_OK);
    playback_free(&b);

    const size_t float_at[] = {mover0 + 8, ball0, ball0 + 44, event0 + 8, event0 + 20};
    const char *float_word[] = {"mover coordinate 2", "ball value 0", "ball value 11", "event value 0",
                                "event value 3"};
    for (size_t i = 0; i < 5; i++) {
        memcpy(c, img, size);
        put_f32(c + float_at[i], i % 2 ? INFINITY : NAN);
        fix_checksum(c, size);
        assert_refused(c, size, float_word[i]);
    }
    free(c);
    free(img);
    playback_free(&a);
}

static void test_any_flipped_body_byte_is_refused(void **state)
{
    (void)state;
    playback a;
    make_playback(&a, SEED + 7, 10, 4, 1);
    unsigned char *img;
    size_t size;
    bsp_error err;
    assert_int_equal(playback_encode(&a, &img, &size, &err), BSP_OK);
    unsigned char *c = malloc(size);
    bsp_test_rng rng;
    bsp_test_rng_seed(&rng, SEED);
    /* FNV-1a changes under any single-byte change, so every flip is caught. */
    for (size_t i = PLAYBACK_HEADER_SIZE; i < size; i++) {
        memcpy(c, img, size);
        c[i] ^= (unsigned char)bsp_test_rng_int(&rng, 1, 255);
        playback b;
        int st = playback_decode(c, size, &b, &err);
        if (st != DEMO_ERR_PLAYBACK)
            fail_msg("seed %u: flip at byte %zu accepted", SEED, i);
    }
    free(c);
    free(img);
    playback_free(&a);
}

static void test_allocation_failure_is_reported(void **state)
{
    (void)state;
    playback a, b;
    make_playback(&a, SEED, 8, 3, 1);
    unsigned char *img;
    size_t size;
    bsp_error err;
    assert_int_equal(playback_encode(&a, &img, &size, &err), BSP_OK);
    bsp_test_counter_reset();
    bsp_test_counter_install();
    for (long n = 0; n < 6; n++) {
        bsp_test_counter_fail_after(n);
        int st = playback_decode(img, size, &b, &err);
        if (st == BSP_OK) {
            playback_free(&b);
            break;
        }
        assert_int_equal(st, BSP_ERR_NOMEM);
        assert_int_equal(bsp_test_counter_live_bytes(), 0);
    }
    bsp_test_counter_fail_after(-1);
    assert_int_equal(bsp_test_counter_live_bytes(), 0);
    bsp_set_allocator(NULL);
    free(img);
    playback_free(&a);
}

static void test_bad_arguments(void **state)
{
    (void)state;
    playback pb;
    bsp_error err;
    assert_int_equal(playback_init(&pb, 0, 1, 0, 1, &err), BSP_ERR_RANGE);
    assert_int_equal(playback_init(&pb, 60, 0, 0, 1, &err), BSP_ERR_RANGE);
    assert_int_equal(playback_init(&pb, 60, 1, 0, NAN, &err), BSP_ERR_RANGE);
    assert_int_equal(playback_init(NULL, 60, 1, 0, 1, &err), BSP_ERR_ARGUMENT);
    assert_int_equal(playback_init(&pb, 60, 1, 1, 1, &err), BSP_OK);
    float s[6] = {0};
    assert_int_equal(playback_append(&pb, s, NULL, NULL, 0, &err), BSP_ERR_ARGUMENT);
    assert_int_equal(playback_append(&pb, NULL, s, NULL, 0, &err), BSP_ERR_ARGUMENT);
    assert_int_equal(playback_append(&pb, s, s, NULL, 1, &err), BSP_ERR_ARGUMENT);
    assert_null(playback_frame_balls(&pb, 0));
    playback_free(&pb);
    assert_int_equal(playback_decode(NULL, 10, &pb, &err), BSP_ERR_ARGUMENT);
    assert_int_equal(playback_decode(NULL, 0, &pb, &err), DEMO_ERR_PLAYBACK);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_round_trip_is_exact),
        cmocka_unit_test(test_empty_playback_round_trips),
        cmocka_unit_test(test_file_round_trip_and_atomic_save),
        cmocka_unit_test(test_every_truncation_is_refused),
        cmocka_unit_test(test_corrupt_header_fields_are_refused),
        cmocka_unit_test(test_corrupt_frames_are_refused),
        cmocka_unit_test(test_any_flipped_body_byte_is_refused),
        cmocka_unit_test(test_allocation_failure_is_reported),
        cmocka_unit_test(test_bad_arguments),
    };
    return cmocka_run_group_tests_name("playback", tests, NULL, NULL);
}
