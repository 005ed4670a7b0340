/* Playback files: recording in memory, the byte image, validated reading
 * and atomic writing. The format is in playback.h. */
#include "playback.h"

#include "util.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static const char playback_magic[8] = {'B', 'S', 'P', 'P', 'L', 'A', 'Y', 0};

/* ---- recording ------------------------------------------------------------ */

int playback_init(playback *pb, uint32_t frame_rate, uint32_t num_balls,
                      uint32_t num_movers, float ball_radius, bsp_error *err)
{
    if (!pb)
        return demo_fail(err, BSP_ERR_ARGUMENT, "playback: NULL playback");
    memset(pb, 0, sizeof *pb);
    if (frame_rate < 1 || frame_rate > 1000)
        return demo_fail(err, BSP_ERR_RANGE, "playback: frame rate %u outside 1..1000", frame_rate);
    if (num_balls < 1 || num_balls > PLAYBACK_MAX_BALLS)
        return demo_fail(err, BSP_ERR_RANGE, "playback: ball count %u outside 1..%u", num_balls,
                        PLAYBACK_MAX_BALLS);
    if (num_movers > PLAYBACK_MAX_MOVERS)
        return demo_fail(err, BSP_ERR_RANGE, "playback: mover count %u above %u", num_movers,
                        PLAYBACK_MAX_MOVERS);
    if (!isfinite(ball_radius) || ball_radius <= 0)
        return demo_fail(err, BSP_ERR_RANGE, "playback: ball radius %g is not a positive number",
                        (double)ball_radius);
    pb->first_event = calloc(1, sizeof *pb->first_event);
    if (!pb->first_event)
        return demo_fail(err, BSP_ERR_NOMEM, "playback: out of memory");
    pb->frame_rate = frame_rate;
    pb->num_balls = num_balls;
    pb->num_movers = num_movers;
    pb->ball_radius = ball_radius;
    return BSP_OK;
}

void playback_free(playback *pb)
{
    if (!pb)
        return;
    free(pb->balls);
    free(pb->movers);
    free(pb->first_event);
    free(pb->events);
    memset(pb, 0, sizeof *pb);
}

/* Grows every per-frame array to hold `need` frames. */
static int playback_reserve_frames(playback *pb, uint32_t need)
{
    if (need <= pb->cap_frames)
        return 0;
    uint32_t cap = pb->cap_frames ? pb->cap_frames : 64;
    while (cap < need)
        cap *= 2;
    float *balls = realloc(pb->balls, (size_t)cap * pb->num_balls * 6 * sizeof(float));
    if (!balls)
        return -1;
    pb->balls = balls;
    if (pb->num_movers) {
        float *movers = realloc(pb->movers, (size_t)cap * pb->num_movers * 3 * sizeof(float));
        if (!movers)
            return -1;
        pb->movers = movers;
    }
    uint32_t *first = realloc(pb->first_event, ((size_t)cap + 1) * sizeof *first);
    if (!first)
        return -1;
    pb->first_event = first;
    pb->cap_frames = cap;
    return 0;
}

int playback_append(playback *pb, const float *balls, const float *movers,
                        const playback_event *events, uint32_t n, bsp_error *err)
{
    if (!pb || !pb->first_event || !balls || (pb->num_movers && !movers) || (n && !events))
        return demo_fail(err, BSP_ERR_ARGUMENT, "playback: NULL argument to append");
    if (pb->num_frames >= PLAYBACK_MAX_FRAMES)
        return demo_fail(err, BSP_ERR_RANGE, "playback: more than %u frames", PLAYBACK_MAX_FRAMES);
    if (n > PLAYBACK_MAX_EVENTS_PER_FRAME || pb->num_events > UINT32_MAX - n)
        return demo_fail(err, BSP_ERR_RANGE, "playback: too many events in frame %u", pb->num_frames);
    if (playback_reserve_frames(pb, pb->num_frames + 1) != 0)
        return demo_fail(err, BSP_ERR_NOMEM, "playback: out of memory at frame %u", pb->num_frames);
    if (n) {
        size_t cap = pb->cap_events;
        void *ev = pb->events;
        if (demo_reserve(&ev, &cap, (size_t)pb->num_events + n, sizeof *pb->events) != 0)
            return demo_fail(err, BSP_ERR_NOMEM, "playback: out of memory at frame %u", pb->num_frames);
        pb->events = ev;
        pb->cap_events = (uint32_t)(cap > UINT32_MAX ? UINT32_MAX : cap);
        memcpy(pb->events + pb->num_events, events, (size_t)n * sizeof *events);
    }
    size_t f = pb->num_frames;
    memcpy(pb->balls + f * pb->num_balls * 6, balls, (size_t)pb->num_balls * 6 * sizeof(float));
    if (pb->num_movers)
        memcpy(pb->movers + f * pb->num_movers * 3, movers, (size_t)pb->num_movers * 3 * sizeof(float));
    pb->num_events += n;
    pb->num_frames++;
    pb->first_event[pb->num_frames] = pb->num_events;
    return BSP_OK;
}

const float *playback_frame_balls(const playback *pb, uint32_t f)
{
    if (!pb || f >= pb->num_frames)
        return NULL;
    return pb->balls + (size_t)f * pb->num_balls * 6;
}

const float *playback_frame_movers(const playback *pb, uint32_t f)
{
    if (!pb || f >= pb->num_frames || !pb->num_movers)
        return NULL;
    return pb->movers + (size_t)f * pb->num_movers * 3;
}

/* ---- byte image ------------------------------------------------------------- */

static uint32_t fnv1a(const unsigned char *p, size_t n)
{
    uint32_t h = 2166136261u;
    for (size_t i = 0; i < n; i++) {
        h ^= p[i];
        h *= 16777619u;
    }
    return h;
}

static size_t playback_frame_bytes(uint32_t num_balls, uint32_t num_movers, uint32_t num_events)
{
    return 8 + (size_t)num_movers * 12 + (size_t)num_balls * 24 + (size_t)num_events * PLAYBACK_EVENT_SIZE;
}

int playback_encode(const playback *pb, unsigned char **out, size_t *size, bsp_error *err)
{
    if (!pb || !out || !size || !pb->first_event)
        return demo_fail(err, BSP_ERR_ARGUMENT, "playback: NULL argument to encode");
    *out = NULL;
    *size = 0;
    size_t total = PLAYBACK_HEADER_SIZE +
                   (size_t)pb->num_frames * playback_frame_bytes(pb->num_balls, pb->num_movers, 0) +
                   (size_t)pb->num_events * PLAYBACK_EVENT_SIZE;
    unsigned char *buf = malloc(total);
    if (!buf)
        return demo_fail(err, BSP_ERR_NOMEM, "playback: out of memory for %zu bytes", total);
    unsigned char *p = buf + PLAYBACK_HEADER_SIZE;
    for (uint32_t f = 0; f < pb->num_frames; f++) {
        uint32_t e0 = pb->first_event[f], e1 = pb->first_event[f + 1];
        demo_put_u32(p, f);
        demo_put_u32(p + 4, e1 - e0);
        p += 8;
        const float *mv = playback_frame_movers(pb, f);
        for (uint32_t i = 0; mv && i < pb->num_movers * 3; i++, p += 4)
            demo_put_f32(p, mv[i]);
        const float *bl = playback_frame_balls(pb, f);
        for (uint32_t i = 0; i < pb->num_balls * 6; i++, p += 4)
            demo_put_f32(p, bl[i]);
        for (uint32_t e = e0; e < e1; e++) {
            const playback_event *ev = &pb->events[e];
            demo_put_u32(p, (uint32_t)ev->a);
            demo_put_u32(p + 4, (uint32_t)ev->b);
            demo_put_f32(p + 8, ev->point[0]);
            demo_put_f32(p + 12, ev->point[1]);
            demo_put_f32(p + 16, ev->point[2]);
            demo_put_f32(p + 20, ev->speed);
            p += PLAYBACK_EVENT_SIZE;
        }
    }
    memcpy(buf, playback_magic, 8);
    demo_put_u32(buf + 8, PLAYBACK_VERSION);
    demo_put_u32(buf + 12, PLAYBACK_HEADER_SIZE);
    demo_put_u32(buf + 16, pb->frame_rate);
    demo_put_u32(buf + 20, pb->num_frames);
    demo_put_u32(buf + 24, pb->num_balls);
    demo_put_u32(buf + 28, pb->num_movers);
    demo_put_f32(buf + 32, pb->ball_radius);
    demo_put_u32(buf + 36, pb->num_events);
    demo_put_u32(buf + 40, fnv1a(buf + PLAYBACK_HEADER_SIZE, total - PLAYBACK_HEADER_SIZE));
    demo_put_u32(buf + 44, 0);
    *out = buf;
    *size = total;
    return BSP_OK;
}

/* Reads n floats, refusing NaN and infinity; names the frame and field. */
static int playback_get_floats(const unsigned char *p, float *dst, size_t n, uint32_t frame,
                                   const char *what, bsp_error *err)
{
    for (size_t i = 0; i < n; i++) {
        dst[i] = demo_get_f32(p + 4 * i);
        if (!isfinite(dst[i]))
            return demo_fail(err, DEMO_ERR_PLAYBACK, "playback: frame %u: %s %zu is not finite", frame,
                            what, i);
    }
    return BSP_OK;
}

int playback_decode(const unsigned char *data, size_t size, playback *pb, bsp_error *err)
{
    if (!pb)
        return demo_fail(err, BSP_ERR_ARGUMENT, "playback: NULL playback");
    memset(pb, 0, sizeof *pb);
    if (!data && size)
        return demo_fail(err, BSP_ERR_ARGUMENT, "playback: NULL data");
    if (size < PLAYBACK_HEADER_SIZE)
        return demo_fail(err, DEMO_ERR_PLAYBACK, "playback: truncated: %zu bytes, shorter than the %u-byte header", size,
                        PLAYBACK_HEADER_SIZE);
    if (memcmp(data, playback_magic, 8) != 0)
        return demo_fail(err, DEMO_ERR_PLAYBACK, "playback: bad magic (not a bsphull playback file)");
    uint32_t version = demo_get_u32(data + 8);
    if (version != PLAYBACK_VERSION)
        return demo_fail(err, DEMO_ERR_PLAYBACK, "playback: version %u, this program reads version %u",
                        version, PLAYBACK_VERSION);
    uint32_t header_size = demo_get_u32(data + 12);
    if (header_size != PLAYBACK_HEADER_SIZE)
        return demo_fail(err, DEMO_ERR_PLAYBACK, "playback: header size %u, expected %u", header_size,
                        PLAYBACK_HEADER_SIZE);
    uint32_t frame_rate = demo_get_u32(data + 16);
    uint32_t num_frames = demo_get_u32(data + 20);
    uint32_t num_balls = demo_get_u32(data + 24);
    uint32_t num_movers = demo_get_u32(data + 28);
    float radius = demo_get_f32(data + 32);
    uint32_t num_events = demo_get_u32(data + 36);
    uint32_t checksum = demo_get_u32(data + 40);
    if (frame_rate < 1 || frame_rate > 1000)
        return demo_fail(err, DEMO_ERR_PLAYBACK, "playback: header: frame rate %u outside 1..1000",
                        frame_rate);
    if (num_frames > PLAYBACK_MAX_FRAMES)
        return demo_fail(err, DEMO_ERR_PLAYBACK, "playback: header: frame count %u above %u", num_frames,
                        PLAYBACK_MAX_FRAMES);
    if (num_balls < 1 || num_balls > PLAYBACK_MAX_BALLS)
        return demo_fail(err, DEMO_ERR_PLAYBACK, "playback: header: ball count %u outside 1..%u",
                        num_balls, PLAYBACK_MAX_BALLS);
    if (num_movers > PLAYBACK_MAX_MOVERS)
        return demo_fail(err, DEMO_ERR_PLAYBACK, "playback: header: mover count %u above %u",
                        num_movers, PLAYBACK_MAX_MOVERS);
    if (!isfinite(radius) || radius <= 0)
        return demo_fail(err, DEMO_ERR_PLAYBACK, "playback: header: ball radius %g is not positive",
                        (double)radius);
    if (demo_get_u32(data + 44) != 0)
        return demo_fail(err, DEMO_ERR_PLAYBACK, "playback: header: reserved field is not zero");
    /* Sizes are checked before anything is allocated, so a forged count
     * cannot make the reader allocate more than the file could hold. */
    size_t body = size - PLAYBACK_HEADER_SIZE;
    size_t frame_fixed = playback_frame_bytes(num_balls, num_movers, 0);
    if ((size_t)num_frames > body / frame_fixed)
        return demo_fail(err, DEMO_ERR_PLAYBACK, "playback: truncated: %u frames of %zu bytes need more than the %zu bytes present",
                        num_frames, frame_fixed, body);
    size_t events_bytes = body - (size_t)num_frames * frame_fixed;
    if (events_bytes != (size_t)num_events * PLAYBACK_EVENT_SIZE) {
        if (events_bytes < (size_t)num_events * PLAYBACK_EVENT_SIZE)
            return demo_fail(err, DEMO_ERR_PLAYBACK, "playback: truncated: %zu bytes, the header's counts need %zu", size,
                            size - events_bytes + (size_t)num_events * PLAYBACK_EVENT_SIZE);
        return demo_fail(err, DEMO_ERR_PLAYBACK, "playback: %zu bytes, the header's counts account for %zu (trailing data)", size,
                        size - events_bytes + (size_t)num_events * PLAYBACK_EVENT_SIZE);
    }
    uint32_t sum = fnv1a(data + PLAYBACK_HEADER_SIZE, body);
    if (sum != checksum)
        return demo_fail(err, DEMO_ERR_PLAYBACK, "playback: checksum 0x%08x, the data sums to 0x%08x",
                        checksum, sum);

    playback tmp;
    int st = playback_init(&tmp, frame_rate, num_balls, num_movers, radius, err);
    if (st != BSP_OK)
        return st;
    if (playback_reserve_frames(&tmp, num_frames ? num_frames : 1) != 0 ||
        (num_events && !(tmp.events = demo_array(num_events, sizeof *tmp.events)))) {
        playback_free(&tmp);
        return demo_fail(err, BSP_ERR_NOMEM, "playback: out of memory");
    }
    tmp.cap_events = num_events;
    const unsigned char *p = data + PLAYBACK_HEADER_SIZE, *end = data + size;
    uint32_t ev_total = 0;
    for (uint32_t f = 0; f < num_frames; f++) {
        /* frame_fixed bytes are present for this and every later frame */
        uint32_t index = demo_get_u32(p), n = demo_get_u32(p + 4);
        if (index != f) {
            st = demo_fail(err, DEMO_ERR_PLAYBACK, "playback: frame %u is numbered %u", f, index);
            goto fail;
        }
        if (n > num_events - ev_total) {
            st = demo_fail(err, DEMO_ERR_PLAYBACK, "playback: frame %u: %u events, more than the header's remaining %u", f, n,
                          num_events - ev_total);
            goto fail;
        }
        size_t need = frame_fixed + (size_t)n * PLAYBACK_EVENT_SIZE;
        if ((size_t)(end - p) < need) {
            st = demo_fail(err, DEMO_ERR_PLAYBACK, "playback: truncated in frame %u", f);
            goto fail;
        }
        p += 8;
        if (num_movers) {
            st = playback_get_floats(p, tmp.movers + (size_t)f * num_movers * 3, (size_t)num_movers * 3,
                                         f, "mover coordinate", err);
            if (st != BSP_OK)
                goto fail;
            p += (size_t)num_movers * 12;
        }
        st = playback_get_floats(p, tmp.balls + (size_t)f * num_balls * 6, (size_t)num_balls * 6, f,
                                     "ball value", err);
        if (st != BSP_OK)
            goto fail;
        p += (size_t)num_balls * 24;
        for (uint32_t e = 0; e < n; e++, p += PLAYBACK_EVENT_SIZE) {
            playback_event *ev = &tmp.events[ev_total + e];
            ev->a = (int32_t)demo_get_u32(p);
            ev->b = (int32_t)demo_get_u32(p + 4);
            if (ev->a < 0 || (uint32_t)ev->a >= num_balls) {
                st = demo_fail(err, DEMO_ERR_PLAYBACK, "playback: frame %u event %u: ball %d out of range",
                              f, e, (int)ev->a);
                goto fail;
            }
            if (ev->b >= 0 ? (uint32_t)ev->b >= num_balls || ev->b == ev->a
                           : ev->b != PLAYBACK_HIT_WORLD &&
                                 (ev->b > PLAYBACK_HIT_MOVER ||
                                  (int64_t)PLAYBACK_HIT_MOVER - ev->b >= (int64_t)num_movers)) {
                st = demo_fail(err, DEMO_ERR_PLAYBACK, "playback: frame %u event %u: other side %d is no ball, world or mover", f, e,
                              (int)ev->b);
                goto fail;
            }
            float v[4];
            st = playback_get_floats(p + 8, v, 4, f, "event value", err);
            if (st != BSP_OK)
                goto fail;
            memcpy(ev->point, v, sizeof ev->point);
            ev->speed = v[3];
        }
        ev_total += n;
        tmp.first_event[f + 1] = ev_total;
        tmp.num_frames = f + 1;
    }
    if (ev_total != num_events) {
        st = demo_fail(err, DEMO_ERR_PLAYBACK, "playback: frames hold %u events, the header says %u",
                      ev_total, num_events);
        goto fail;
    }
    tmp.num_events = ev_total;
    *pb = tmp;
    demo_error_clear(err);
    return BSP_OK;
fail:
    playback_free(&tmp);
    return st;
}

/* ---- files ------------------------------------------------------------------------ */

int playback_save(const playback *pb, const char *path, bsp_error *err)
{
    if (!path)
        return demo_fail(err, BSP_ERR_ARGUMENT, "playback: NULL path");
    unsigned char *buf;
    size_t size;
    int st = playback_encode(pb, &buf, &size, err);
    if (st != BSP_OK)
        return st;
    size_t plen = strlen(path);
    char *tmp = malloc(plen + 16);
    if (!tmp) {
        free(buf);
        return demo_fail(err, BSP_ERR_NOMEM, "playback: out of memory");
    }
    memcpy(tmp, path, plen);
    memcpy(tmp + plen, ".tmp.XXXXXX", 12);
    int fd = mkstemp(tmp);
    if (fd < 0) {
        st = demo_fail(err, BSP_ERR_IO, "playback: cannot create a temporary file beside %s: %s", path,
                      strerror(errno));
        goto done;
    }
    FILE *f = fdopen(fd, "wb");
    if (!f) {
        close(fd);
        unlink(tmp);
        st = demo_fail(err, BSP_ERR_IO, "playback: %s: %s", tmp, strerror(errno));
        goto done;
    }
    int ok = fwrite(buf, 1, size, f) == size;
    ok = (fflush(f) == 0) && ok;
    ok = (fsync(fileno(f)) == 0) && ok;
    ok = (fclose(f) == 0) && ok;
    if (!ok) {
        st = demo_fail(err, BSP_ERR_IO, "playback: writing %s failed: %s", tmp, strerror(errno));
        unlink(tmp);
        goto done;
    }
    if (rename(tmp, path) != 0) {
        st = demo_fail(err, BSP_ERR_IO, "playback: renaming %s to %s failed: %s", tmp, path,
                      strerror(errno));
        unlink(tmp);
        goto done;
    }
    st = BSP_OK;
    demo_error_clear(err);
done:
    free(tmp);
    free(buf);
    return st;
}

int playback_load(const char *path, playback *pb, bsp_error *err)
{
    if (!path || !pb)
        return demo_fail(err, BSP_ERR_ARGUMENT, "playback: NULL argument to load");
    memset(pb, 0, sizeof *pb);
    FILE *f = fopen(path, "rb");
    if (!f)
        return demo_fail(err, BSP_ERR_IO, "playback: cannot open %s: %s", path, strerror(errno));
    unsigned char *buf = NULL;
    size_t len = 0, cap = 0;
    int st = BSP_OK;
    for (;;) {
        void *b = buf;
        if (demo_reserve(&b, &cap, len + 65536, 1) != 0) {
            st = demo_fail(err, BSP_ERR_NOMEM, "playback: out of memory reading %s", path);
            break;
        }
        buf = b;
        size_t got = fread(buf + len, 1, cap - len, f);
        len += got;
        if (got == 0) {
            if (ferror(f))
                st = demo_fail(err, BSP_ERR_IO, "playback: reading %s failed", path);
            break;
        }
    }
    fclose(f);
    if (st == BSP_OK) {
        st = playback_decode(buf, len, pb, err);
        if (st != BSP_OK && err) {
            /* prefix the file name so the message says where */
            char msg[2 * sizeof err->message + 8];
            snprintf(msg, sizeof msg, "%.255s: %s", path, err->message);
            memcpy(err->message, msg, sizeof err->message - 1);
            err->message[sizeof err->message - 1] = '\0';
        }
    }
    free(buf);
    return st;
}
