/* Playback files: recording in memory, the byte image, validated reading
 * and atomic writing. The format is in playback.h. */
#include "playback.h"

#include "bytes.h"
#include "mem.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static const char bsp_playback_magic[8] = {'B', 'S', 'P', 'P', 'L', 'A', 'Y', 0};

/* ---- recording ------------------------------------------------------------ */

int bsp_playback_init(bsp_playback *pb, uint32_t frame_rate, uint32_t num_balls,
                      uint32_t num_movers, float ball_radius, bsp_error *err)
{
    if (!pb)
        return bsp_fail(err, BSP_ERR_ARGUMENT, 0, "playback: NULL playback");
    memset(pb, 0, sizeof *pb);
    if (frame_rate < 1 || frame_rate > 1000)
        return bsp_fail(err, BSP_ERR_RANGE, 0, "playback: frame rate %u outside 1..1000", frame_rate);
    if (num_balls < 1 || num_balls > BSP_PLAYBACK_MAX_BALLS)
        return bsp_fail(err, BSP_ERR_RANGE, 0, "playback: ball count %u outside 1..%u", num_balls,
                        BSP_PLAYBACK_MAX_BALLS);
    if (num_movers > BSP_PLAYBACK_MAX_MOVERS)
        return bsp_fail(err, BSP_ERR_RANGE, 0, "playback: mover count %u above %u", num_movers,
                        BSP_PLAYBACK_MAX_MOVERS);
    if (!isfinite(ball_radius) || ball_radius <= 0)
        return bsp_fail(err, BSP_ERR_RANGE, 0, "playback: ball radius %g is not a positive number",
                        (double)ball_radius);
    pb->first_event = bsp_mem_calloc(1, sizeof *pb->first_event);
    if (!pb->first_event)
        return bsp_fail(err, BSP_ERR_NOMEM, 0, "playback: out of memory");
    pb->frame_rate = frame_rate;
    pb->num_balls = num_balls;
    pb->num_movers = num_movers;
    pb->ball_radius = ball_radius;
    return BSP_OK;
}

void bsp_playback_free(bsp_playback *pb)
{
    if (!pb)
        return;
    bsp_mem_free(pb->balls);
    bsp_mem_free(pb->movers);
    bsp_mem_free(pb->first_event);
    bsp_mem_free(pb->events);
    memset(pb, 0, sizeof *pb);
}

/* Grows every per-frame array to hold `need` frames. */
static int bsp_playback_reserve_frames(bsp_playback *pb, uint32_t need)
{
    if (need <= pb->cap_frames)
        return 0;
    uint32_t cap = pb->cap_frames ? pb->cap_frames : 64;
    while (cap < need)
        cap *= 2;
    float *balls = bsp_mem_realloc(pb->balls, (size_t)cap * pb->num_balls * 6 * sizeof(float));
    if (!balls)
        return -1;
    pb->balls = balls;
    if (pb->num_movers) {
        float *movers = bsp_mem_realloc(pb->movers, (size_t)cap * pb->num_movers * 3 * sizeof(float));
        if (!movers)
            return -1;
        pb->movers = movers;
    }
    uint32_t *first = bsp_mem_realloc(pb->first_event, ((size_t)cap + 1) * sizeof *first);
    if (!first)
        return -1;
    pb->first_event = first;
    pb->cap_frames = cap;
    return 0;
}

int bsp_playback_append(bsp_playback *pb, const float *balls, const float *movers,
                        const bsp_playback_event *events, uint32_t n, bsp_error *err)
{
    if (!pb || !pb->first_event || !balls || (pb->num_movers && !movers) || (n && !events))
        return bsp_fail(err, BSP_ERR_ARGUMENT, 0, "playback: NULL argument to append");
    if (pb->num_frames >= BSP_PLAYBACK_MAX_FRAMES)
        return bsp_fail(err, BSP_ERR_RANGE, 0, "playback: more than %u frames", BSP_PLAYBACK_MAX_FRAMES);
    if (n > BSP_PLAYBACK_MAX_EVENTS_PER_FRAME || pb->num_events > UINT32_MAX - n)
        return bsp_fail(err, BSP_ERR_RANGE, 0, "playback: too many events in frame %u", pb->num_frames);
    if (bsp_playback_reserve_frames(pb, pb->num_frames + 1) != 0)
        return bsp_fail(err, BSP_ERR_NOMEM, 0, "playback: out of memory at frame %u", pb->num_frames);
    if (n) {
        size_t cap = pb->cap_events;
        void *ev = pb->events;
        if (bsp_mem_reserve(&ev, &cap, (size_t)pb->num_events + n, sizeof *pb->events) != 0)
            return bsp_fail(err, BSP_ERR_NOMEM, 0, "playback: out of memory at frame %u", pb->num_frames);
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

const float *bsp_playback_frame_balls(const bsp_playback *pb, uint32_t f)
{
    if (!pb || f >= pb->num_frames)
        return NULL;
    return pb->balls + (size_t)f * pb->num_balls * 6;
}

const float *bsp_playback_frame_movers(const bsp_playback *pb, uint32_t f)
{
    if (!pb || f >= pb->num_frames || !pb->num_movers)
        return NULL;
    return pb->movers + (size_t)f * pb->num_movers * 3;
}

/* ---- byte image ------------------------------------------------------------- */

static uint32_t bsp_fnv1a(const unsigned char *p, size_t n)
{
    uint32_t h = 2166136261u;
    for (size_t i = 0; i < n; i++) {
        h ^= p[i];
        h *= 16777619u;
    }
    return h;
}

static size_t bsp_playback_frame_bytes(uint32_t num_balls, uint32_t num_movers, uint32_t num_events)
{
    return 8 + (size_t)num_movers * 12 + (size_t)num_balls * 24 + (size_t)num_events * BSP_PLAYBACK_EVENT_SIZE;
}

int bsp_playback_encode(const bsp_playback *pb, unsigned char **out, size_t *size, bsp_error *err)
{
    if (!pb || !out || !size || !pb->first_event)
        return bsp_fail(err, BSP_ERR_ARGUMENT, 0, "playback: NULL argument to encode");
    *out = NULL;
    *size = 0;
    size_t total = BSP_PLAYBACK_HEADER_SIZE +
                   (size_t)pb->num_frames * bsp_playback_frame_bytes(pb->num_balls, pb->num_movers, 0) +
                   (size_t)pb->num_events * BSP_PLAYBACK_EVENT_SIZE;
    unsigned char *buf = bsp_mem_alloc(total);
    if (!buf)
        return bsp_fail(err, BSP_ERR_NOMEM, 0, "playback: out of memory for %zu bytes", total);
    unsigned char *p = buf + BSP_PLAYBACK_HEADER_SIZE;
    for (uint32_t f = 0; f < pb->num_frames; f++) {
        uint32_t e0 = pb->first_event[f], e1 = pb->first_event[f + 1];
        bsp_put_u32(p, f);
        bsp_put_u32(p + 4, e1 - e0);
        p += 8;
        const float *mv = bsp_playback_frame_movers(pb, f);
        for (uint32_t i = 0; mv && i < pb->num_movers * 3; i++, p += 4)
            bsp_put_f32(p, mv[i]);
        const float *bl = bsp_playback_frame_balls(pb, f);
        for (uint32_t i = 0; i < pb->num_balls * 6; i++, p += 4)
            bsp_put_f32(p, bl[i]);
        for (uint32_t e = e0; e < e1; e++) {
            const bsp_playback_event *ev = &pb->events[e];
            bsp_put_u32(p, (uint32_t)ev->a);
            bsp_put_u32(p + 4, (uint32_t)ev->b);
            bsp_put_f32(p + 8, ev->point[0]);
            bsp_put_f32(p + 12, ev->point[1]);
            bsp_put_f32(p + 16, ev->point[2]);
            bsp_put_f32(p + 20, ev->speed);
            p += BSP_PLAYBACK_EVENT_SIZE;
        }
    }
    memcpy(buf, bsp_playback_magic, 8);
    bsp_put_u32(buf + 8, BSP_PLAYBACK_VERSION);
    bsp_put_u32(buf + 12, BSP_PLAYBACK_HEADER_SIZE);
    bsp_put_u32(buf + 16, pb->frame_rate);
    bsp_put_u32(buf + 20, pb->num_frames);
    bsp_put_u32(buf + 24, pb->num_balls);
    bsp_put_u32(buf + 28, pb->num_movers);
    bsp_put_f32(buf + 32, pb->ball_radius);
    bsp_put_u32(buf + 36, pb->num_events);
    bsp_put_u32(buf + 40, bsp_fnv1a(buf + BSP_PLAYBACK_HEADER_SIZE, total - BSP_PLAYBACK_HEADER_SIZE));
    bsp_put_u32(buf + 44, 0);
    *out = buf;
    *size = total;
    return BSP_OK;
}

/* Reads n floats, refusing NaN and infinity; names the frame and field. */
static int bsp_playback_get_floats(const unsigned char *p, float *dst, size_t n, uint32_t frame,
                                   const char *what, bsp_error *err)
{
    for (size_t i = 0; i < n; i++) {
        dst[i] = bsp_get_f32(p + 4 * i);
        if (!isfinite(dst[i]))
            return bsp_fail(err, BSP_ERR_PLAYBACK, 0, "playback: frame %u: %s %zu is not finite", frame,
                            what, i);
    }
    return BSP_OK;
}

int bsp_playback_decode(const unsigned char *data, size_t size, bsp_playback *pb, bsp_error *err)
{
    if (!pb)
        return bsp_fail(err, BSP_ERR_ARGUMENT, 0, "playback: NULL playback");
    memset(pb, 0, sizeof *pb);
    if (!data && size)
        return bsp_fail(err, BSP_ERR_ARGUMENT, 0, "playback: NULL data");
    if (size < BSP_PLAYBACK_HEADER_SIZE)
        return bsp_fail(err, BSP_ERR_PLAYBACK, 0,
                        "playback: truncated: %zu bytes, shorter than the %u-byte header", size,
                        BSP_PLAYBACK_HEADER_SIZE);
    if (memcmp(data, bsp_playback_magic, 8) != 0)
        return bsp_fail(err, BSP_ERR_PLAYBACK, 0, "playback: bad magic (not a bsphull playback file)");
    uint32_t version = bsp_get_u32(data + 8);
    if (version != BSP_PLAYBACK_VERSION)
        return bsp_fail(err, BSP_ERR_PLAYBACK, 0, "playback: version %u, this program reads version %u",
                        version, BSP_PLAYBACK_VERSION);
    uint32_t header_size = bsp_get_u32(data + 12);
    if (header_size != BSP_PLAYBACK_HEADER_SIZE)
        return bsp_fail(err, BSP_ERR_PLAYBACK, 0, "playback: header size %u, expected %u", header_size,
                        BSP_PLAYBACK_HEADER_SIZE);
    uint32_t frame_rate = bsp_get_u32(data + 16);
    uint32_t num_frames = bsp_get_u32(data + 20);
    uint32_t num_balls = bsp_get_u32(data + 24);
    uint32_t num_movers = bsp_get_u32(data + 28);
    float radius = bsp_get_f32(data + 32);
    uint32_t num_events = bsp_get_u32(data + 36);
    uint32_t checksum = bsp_get_u32(data + 40);
    if (frame_rate < 1 || frame_rate > 1000)
        return bsp_fail(err, BSP_ERR_PLAYBACK, 0, "playback: header: frame rate %u outside 1..1000",
                        frame_rate);
    if (num_frames > BSP_PLAYBACK_MAX_FRAMES)
        return bsp_fail(err, BSP_ERR_PLAYBACK, 0, "playback: header: frame count %u above %u", num_frames,
                        BSP_PLAYBACK_MAX_FRAMES);
    if (num_balls < 1 || num_balls > BSP_PLAYBACK_MAX_BALLS)
        return bsp_fail(err, BSP_ERR_PLAYBACK, 0, "playback: header: ball count %u outside 1..%u",
                        num_balls, BSP_PLAYBACK_MAX_BALLS);
    if (num_movers > BSP_PLAYBACK_MAX_MOVERS)
        return bsp_fail(err, BSP_ERR_PLAYBACK, 0, "playback: header: mover count %u above %u",
                        num_movers, BSP_PLAYBACK_MAX_MOVERS);
    if (!isfinite(radius) || radius <= 0)
        return bsp_fail(err, BSP_ERR_PLAYBACK, 0, "playback: header: ball radius %g is not positive",
                        (double)radius);
    if (bsp_get_u32(data + 44) != 0)
        return bsp_fail(err, BSP_ERR_PLAYBACK, 0, "playback: header: reserved field is not zero");
    /* Sizes are checked before anything is allocated, so a forged count
     * cannot make the reader allocate more than the file could hold. */
    size_t body = size - BSP_PLAYBACK_HEADER_SIZE;
    size_t frame_fixed = bsp_playback_frame_bytes(num_balls, num_movers, 0);
    if ((size_t)num_frames > body / frame_fixed)
        return bsp_fail(err, BSP_ERR_PLAYBACK, 0,
                        "playback: truncated: %u frames of %zu bytes need more than the %zu bytes present",
                        num_frames, frame_fixed, body);
    size_t events_bytes = body - (size_t)num_frames * frame_fixed;
    if (events_bytes != (size_t)num_events * BSP_PLAYBACK_EVENT_SIZE) {
        if (events_bytes < (size_t)num_events * BSP_PLAYBACK_EVENT_SIZE)
            return bsp_fail(err, BSP_ERR_PLAYBACK, 0,
                            "playback: truncated: %zu bytes, the header's counts need %zu", size,
                            size - events_bytes + (size_t)num_events * BSP_PLAYBACK_EVENT_SIZE);
        return bsp_fail(err, BSP_ERR_PLAYBACK, 0,
                        "playback: %zu bytes, the header's counts account for %zu (trailing data)", size,
                        size - events_bytes + (size_t)num_events * BSP_PLAYBACK_EVENT_SIZE);
    }
    uint32_t sum = bsp_fnv1a(data + BSP_PLAYBACK_HEADER_SIZE, body);
    if (sum != checksum)
        return bsp_fail(err, BSP_ERR_PLAYBACK, 0, "playback: checksum 0x%08x, the data sums to 0x%08x",
                        checksum, sum);

    bsp_playback tmp;
    int st = bsp_playback_init(&tmp, frame_rate, num_balls, num_movers, radius, err);
    if (st != BSP_OK)
        return st;
    if (bsp_playback_reserve_frames(&tmp, num_frames ? num_frames : 1) != 0 ||
        (num_events && !(tmp.events = bsp_mem_array(num_events, sizeof *tmp.events)))) {
        bsp_playback_free(&tmp);
        return bsp_fail(err, BSP_ERR_NOMEM, 0, "playback: out of memory");
    }
    tmp.cap_events = num_events;
    const unsigned char *p = data + BSP_PLAYBACK_HEADER_SIZE, *end = data + size;
    uint32_t ev_total = 0;
    for (uint32_t f = 0; f < num_frames; f++) {
        /* frame_fixed bytes are present for this and every later frame */
        uint32_t index = bsp_get_u32(p), n = bsp_get_u32(p + 4);
        if (index != f) {
            st = bsp_fail(err, BSP_ERR_PLAYBACK, 0, "playback: frame %u is numbered %u", f, index);
            goto fail;
        }
        if (n > num_events - ev_total) {
            st = bsp_fail(err, BSP_ERR_PLAYBACK, 0,
                          "playback: frame %u: %u events, more than the header's remaining %u", f, n,
                          num_events - ev_total);
            goto fail;
        }
        size_t need = frame_fixed + (size_t)n * BSP_PLAYBACK_EVENT_SIZE;
        if ((size_t)(end - p) < need) {
            st = bsp_fail(err, BSP_ERR_PLAYBACK, 0, "playback: truncated in frame %u", f);
            goto fail;
        }
        p += 8;
        if (num_movers) {
            st = bsp_playback_get_floats(p, tmp.movers + (size_t)f * num_movers * 3, (size_t)num_movers * 3,
                                         f, "mover coordinate", err);
            if (st != BSP_OK)
                goto fail;
            p += (size_t)num_movers * 12;
        }
        st = bsp_playback_get_floats(p, tmp.balls + (size_t)f * num_balls * 6, (size_t)num_balls * 6, f,
                                     "ball value", err);
        if (st != BSP_OK)
            goto fail;
        p += (size_t)num_balls * 24;
        for (uint32_t e = 0; e < n; e++, p += BSP_PLAYBACK_EVENT_SIZE) {
            bsp_playback_event *ev = &tmp.events[ev_total + e];
            ev->a = (int32_t)bsp_get_u32(p);
            ev->b = (int32_t)bsp_get_u32(p + 4);
            if (ev->a < 0 || (uint32_t)ev->a >= num_balls) {
                st = bsp_fail(err, BSP_ERR_PLAYBACK, 0, "playback: frame %u event %u: ball %d out of range",
                              f, e, (int)ev->a);
                goto fail;
            }
            if (ev->b >= 0 ? (uint32_t)ev->b >= num_balls || ev->b == ev->a
                           : ev->b != BSP_PLAYBACK_HIT_WORLD &&
                                 (ev->b > BSP_PLAYBACK_HIT_MOVER ||
                                  (int64_t)BSP_PLAYBACK_HIT_MOVER - ev->b >= (int64_t)num_movers)) {
                st = bsp_fail(err, BSP_ERR_PLAYBACK, 0,
                              "playback: frame %u event %u: other side %d is no ball, world or mover", f, e,
                              (int)ev->b);
                goto fail;
            }
            float v[4];
            st = bsp_playback_get_floats(p + 8, v, 4, f, "event value", err);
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
        st = bsp_fail(err, BSP_ERR_PLAYBACK, 0, "playback: frames hold %u events, the header says %u",
                      ev_total, num_events);
        goto fail;
    }
    tmp.num_events = ev_total;
    *pb = tmp;
    bsp_error_clear(err);
    return BSP_OK;
fail:
    bsp_playback_free(&tmp);
    return st;
}

/* ---- files ------------------------------------------------------------------------ */

int bsp_playback_save(const bsp_playback *pb, const char *path, bsp_error *err)
{
    if (!path)
        return bsp_fail(err, BSP_ERR_ARGUMENT, 0, "playback: NULL path");
    unsigned char *buf;
    size_t size;
    int st = bsp_playback_encode(pb, &buf, &size, err);
    if (st != BSP_OK)
        return st;
    size_t plen = strlen(path);
    char *tmp = bsp_mem_alloc(plen + 16);
    if (!tmp) {
        bsp_mem_free(buf);
        return bsp_fail(err, BSP_ERR_NOMEM, 0, "playback: out of memory");
    }
    memcpy(tmp, path, plen);
    memcpy(tmp + plen, ".tmp.XXXXXX", 12);
    int fd = mkstemp(tmp);
    if (fd < 0) {
        st = bsp_fail(err, BSP_ERR_IO, 0, "playback: cannot create a temporary file beside %s: %s", path,
                      strerror(errno));
        goto done;
    }
    FILE *f = fdopen(fd, "wb");
    if (!f) {
        close(fd);
        unlink(tmp);
        st = bsp_fail(err, BSP_ERR_IO, 0, "playback: %s: %s", tmp, strerror(errno));
        goto done;
    }
    int ok = fwrite(buf, 1, size, f) == size;
    ok = (fflush(f) == 0) && ok;
    ok = (fsync(fileno(f)) == 0) && ok;
    ok = (fclose(f) == 0) && ok;
    if (!ok) {
        st = bsp_fail(err, BSP_ERR_IO, 0, "playback: writing %s failed: %s", tmp, strerror(errno));
        unlink(tmp);
        goto done;
    }
    if (rename(tmp, path) != 0) {
        st = bsp_fail(err, BSP_ERR_IO, 0, "playback: renaming %s to %s failed: %s", tmp, path,
                      strerror(errno));
        unlink(tmp);
        goto done;
    }
    st = BSP_OK;
    bsp_error_clear(err);
done:
    bsp_mem_free(tmp);
    bsp_mem_free(buf);
    return st;
}

int bsp_playback_load(const char *path, bsp_playback *pb, bsp_error *err)
{
    if (!path || !pb)
        return bsp_fail(err, BSP_ERR_ARGUMENT, 0, "playback: NULL argument to load");
    memset(pb, 0, sizeof *pb);
    FILE *f = fopen(path, "rb");
    if (!f)
        return bsp_fail(err, BSP_ERR_IO, 0, "playback: cannot open %s: %s", path, strerror(errno));
    unsigned char *buf = NULL;
    size_t len = 0, cap = 0;
    int st = BSP_OK;
    for (;;) {
        void *b = buf;
        if (bsp_mem_reserve(&b, &cap, len + 65536, 1) != 0) {
            st = bsp_fail(err, BSP_ERR_NOMEM, 0, "playback: out of memory reading %s", path);
            break;
        }
        buf = b;
        size_t got = fread(buf + len, 1, cap - len, f);
        len += got;
        if (got == 0) {
            if (ferror(f))
                st = bsp_fail(err, BSP_ERR_IO, 0, "playback: reading %s failed", path);
            break;
        }
    }
    fclose(f);
    if (st == BSP_OK) {
        st = bsp_playback_decode(buf, len, pb, err);
        if (st != BSP_OK && err) {
            /* prefix the file name so the message says where */
            char msg[2 * sizeof err->message + 8];
            snprintf(msg, sizeof msg, "%.255s: %s", path, err->message);
            memcpy(err->message, msg, sizeof err->message - 1);
            err->message[sizeof err->message - 1] = '\0';
        }
    }
    bsp_mem_free(buf);
    return st;
}
