/* bsphull beside Embree (ray tracing) and Bullet (collision) on E1M1, one
 * core, thread CPU time, on the query sets of bench_trace.c: short segments
 * of 1-40 units from random free points and long ones between two random
 * free points, generated with the same seeds and the same free-point test.
 *
 * The level as triangles, two ways:
 * - "mesh": every side of every world brush that blocks, as a fan (brute.h's
 *   polytopes: vertices of plane triples, grouped by plane). A segment from
 *   a free point enters solid exactly where it first crosses one of these
 *   polygons, so this is the same solid the hulls are compiled from: point
 *   rays against the brushes that are solid or sky in the point hull; box
 *   sweeps against those solid in box hulls (solid, sky and clip).
 * - "facemesh": the level's visible faces (bsp_faces_build, world faces of
 *   solid and sky brushes), the render mesh, which a game might hand to a
 *   physics engine. It has no clip brushes and, the level being sealed, no
 *   faces looking into the void: a segment starting in the void outside
 *   the rooms (the free points fill the level's bounding box) passes
 *   through the outer side of a wall and meets its inner face, or nothing.
 *
 * Embree (3.x, one thread, high build quality, default scene flags):
 * rtcIntersect1 per segment (the segment as a ray, tfar = its length), and
 * rtcIntersect4/8/16 packets of consecutive segments. Bullet (single
 * precision): btCollisionWorld::rayTest for point rays and convexSweepTest
 * of a btBoxShape (the player hull -16,-16,-24..16,16,32: half extents
 * 16,16,28 about z + 4; Bullet's default 0.04 margin rounds its edges)
 * against a quantized btBvhTriangleMeshShape. bsphull: bsp_trace_line on
 * the point hull and bsp_trace_box with the player box on the same
 * segments. Agreement: the share of segments where bsphull and the other
 * agree on hit / no hit, and on common hits the median |fraction
 * difference| (and in units); bsphull's fraction is backed off BSP_SKIN
 * from the plane, Embree's and Bullet's are the contact itself.
 *
 * Prints name=value unit lines. BSP_BENCH_SCALE (default 1) scales the
 * time spent per measurement; with BSP_RIVAL_VERBOSE set, the first few
 * segments where a rival and bsphull disagree on hit / no hit go to stderr. */
#include "bsphull.h"
#include "bsphull_compile.h"
extern "C" {
#include "brute.h"
#include "testutil.h"
}

#include <embree3/rtcore.h>

#include <btBulletCollisionCommon.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <functional>
#include <string>
#include <vector>

#include <pmmintrin.h>
#include <xmmintrin.h>

namespace {

double bsp_rival_now()
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

double bsp_rival_wall()
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

double bsp_rival_scale()
{
    const char *s = getenv("BSP_BENCH_SCALE");
    double v = s ? atof(s) : 1.0;
    return v > 0 ? v : 1.0;
}

volatile double bsp_rival_sink;

const float bsp_rival_player_mins[3] = {-16, -16, -24}, bsp_rival_player_maxs[3] = {16, 16, 32};

/* ---- the query sets, as bench_trace.c makes them ------------------------------ */

struct bsp_rival_level {
    bsp_model *m;
    float mins[3], maxs[3];
};

int bsp_rival_free_at(const bsp_model *m, const bsp_hull *h, const float p[3])
{
    int c = bsp_point_contents(m, h, p);
    return c != BSP_CONTENTS_SOLID && c != BSP_CONTENTS_SKY;
}

void bsp_rival_free_point(const bsp_rival_level &lv, const bsp_hull *h, bsp_test_rng *r, float p[3])
{
    const bsp_hull *h0 = bsp_model_hull(lv.m, 0, 0);
    for (int tries = 0; tries < 100000; tries++) {
        for (int a = 0; a < 3; a++)
            p[a] = (float)bsp_test_rng_uniform(r, lv.mins[a], lv.maxs[a]);
        if (bsp_rival_free_at(lv.m, h, p) && bsp_rival_free_at(lv.m, h0, p))
            return;
    }
}

struct bsp_rival_segs {
    std::vector<std::array<float, 3>> a, b;
    std::vector<float> len;
    int n = 0;
};

/* Short: 1-40 units in a random direction; long: between two free points. */
bsp_rival_segs bsp_rival_make_segs(const bsp_rival_level &lv, const bsp_hull *h, int longs, int n,
                                   uint64_t seed)
{
    bsp_test_rng r;
    bsp_test_rng_seed(&r, seed);
    bsp_rival_segs out;
    out.a.resize((size_t)n);
    out.b.resize((size_t)n);
    out.len.resize((size_t)n);
    out.n = n;
    for (int i = 0; i < n; i++) {
        float *a = out.a[(size_t)i].data(), *b = out.b[(size_t)i].data();
        bsp_rival_free_point(lv, h, &r, a);
        if (longs) {
            bsp_rival_free_point(lv, h, &r, b);
        } else {
            double d[3], l;
            do {
                for (int k = 0; k < 3; k++)
                    d[k] = bsp_test_rng_uniform(&r, -1, 1);
                l = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
            } while (l < 0.1 || l > 1);
            double len = bsp_test_rng_uniform(&r, 1, 40);
            for (int k = 0; k < 3; k++)
                b[k] = (float)(a[k] + d[k] / l * len);
        }
        double dx = b[0] - a[0], dy = b[1] - a[1], dz = b[2] - a[2];
        out.len[(size_t)i] = (float)sqrt(dx * dx + dy * dy + dz * dz);
    }
    return out;
}

/* ---- triangle meshes ---------------------------------------------------------- */

struct bsp_rival_mesh {
    std::vector<float> v;       /* xyz */
    std::vector<unsigned> tri;  /* three vertex indices each */
    size_t num_triangles() const { return tri.size() / 3; }
    void add_fan(const std::vector<std::array<double, 3>> &poly)
    {
        unsigned base = (unsigned)(v.size() / 3);
        for (const auto &p : poly)
            for (int k = 0; k < 3; k++)
                v.push_back((float)p[(size_t)k]);
        for (unsigned k = 1; k + 1 < poly.size(); k++) {
            tri.push_back(base);
            tri.push_back(base + k);
            tri.push_back(base + k + 1);
        }
    }
};

/* Each plane's face of a brush: the polytope's vertices on the plane, in
 * angular order about their centroid. */
void bsp_rival_brush_faces(const bsp_brute_brush &br, bsp_rival_mesh &mesh)
{
    for (int j = 0; j < br.num_planes; j++) {
        const double *pl = br.planes[j];
        std::vector<std::array<double, 3>> poly;
        for (int i = 0; i < br.num_vertices; i++) {
            const double *x = br.vertices[i];
            if (fabs(pl[0] * x[0] + pl[1] * x[1] + pl[2] * x[2] - pl[3]) <= 1e-4)
                poly.push_back({x[0], x[1], x[2]});
        }
        if (poly.size() < 3)
            continue;
        double c[3] = {0, 0, 0};
        for (const auto &p : poly)
            for (int k = 0; k < 3; k++)
                c[k] += p[(size_t)k] / (double)poly.size();
        /* u, w: a basis of the plane */
        int ax = fabs(pl[0]) < fabs(pl[1]) ? (fabs(pl[0]) < fabs(pl[2]) ? 0 : 2)
                                           : (fabs(pl[1]) < fabs(pl[2]) ? 1 : 2);
        double e[3] = {0, 0, 0};
        e[ax] = 1;
        double u[3] = {pl[1] * e[2] - pl[2] * e[1], pl[2] * e[0] - pl[0] * e[2],
                       pl[0] * e[1] - pl[1] * e[0]};
        double ul = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
        for (double &x : u)
            x /= ul;
        double w[3] = {pl[1] * u[2] - pl[2] * u[1], pl[2] * u[0] - pl[0] * u[2],
                       pl[0] * u[1] - pl[1] * u[0]};
        auto angle = [&](const std::array<double, 3> &p) {
            double d[3] = {p[0] - c[0], p[1] - c[1], p[2] - c[2]};
            return atan2(d[0] * w[0] + d[1] * w[1] + d[2] * w[2], d[0] * u[0] + d[1] * u[1] + d[2] * u[2]);
        };
        std::sort(poly.begin(), poly.end(),
                  [&](const std::array<double, 3> &p, const std::array<double, 3> &q) {
                      return angle(p) < angle(q);
                  });
        mesh.add_fan(poly);
    }
}

/* box 0: brushes solid or sky in the point hull; 1: solid in box hulls. */
bsp_rival_mesh bsp_rival_mesh_from_brushes(const bsp_brute &brute, int box)
{
    bsp_rival_mesh mesh;
    for (int i = 0; i < brute.num_brushes; i++) {
        const bsp_brute_brush &br = brute.brushes[i];
        if (br.submodel != 0)
            continue;
        int c = box ? br.box_contents : br.point_contents;
        if (c == BSP_CONTENTS_SOLID || c == BSP_CONTENTS_SKY)
            bsp_rival_brush_faces(br, mesh);
    }
    return mesh;
}

bsp_rival_mesh bsp_rival_mesh_from_faces(const bsp_face_set &fs)
{
    bsp_rival_mesh mesh;
    for (size_t i = 0; i < fs.num_faces; i++) {
        const bsp_face &f = fs.faces[i];
        if (f.submodel != 0 || (f.contents != BSP_CONTENTS_SOLID && f.contents != BSP_CONTENTS_SKY))
            continue;
        std::vector<std::array<double, 3>> poly;
        for (uint32_t k = 0; k < f.num_vertices; k++) {
            const float *x = fs.vertices + 3 * (size_t)(f.first_vertex + k);
            poly.push_back({x[0], x[1], x[2]});
        }
        mesh.add_fan(poly);
    }
    return mesh;
}

/* ---- Embree ------------------------------------------------------------------ */

size_t bsp_rival_embree_bytes;

bool bsp_rival_embree_memory(void *, ssize_t bytes, bool)
{
    bsp_rival_embree_bytes += (size_t)bytes;
    return true;
}

struct bsp_rival_embree {
    RTCDevice dev = nullptr;
    RTCScene scene = nullptr;
    double build_s = 0;
    size_t bytes = 0;

    explicit bsp_rival_embree(const bsp_rival_mesh &mesh)
    {
        dev = rtcNewDevice("threads=1");
        rtcSetDeviceMemoryMonitorFunction(dev, bsp_rival_embree_memory, nullptr);
        size_t before = bsp_rival_embree_bytes;
        double t0 = bsp_rival_wall();
        scene = rtcNewScene(dev);
        rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_HIGH);
        RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
        float *vb = (float *)rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                     3 * sizeof(float), mesh.v.size() / 3);
        unsigned *ib = (unsigned *)rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                           3 * sizeof(unsigned), mesh.num_triangles());
        memcpy(vb, mesh.v.data(), mesh.v.size() * sizeof(float));
        memcpy(ib, mesh.tri.data(), mesh.tri.size() * sizeof(unsigned));
        rtcSetGeometryBuildQuality(g, RTC_BUILD_QUALITY_HIGH);
        rtcCommitGeometry(g);
        rtcAttachGeometry(scene, g);
        rtcReleaseGeometry(g);
        rtcCommitScene(scene);
        build_s = bsp_rival_wall() - t0;
        bytes = bsp_rival_embree_bytes - before;
    }
    ~bsp_rival_embree()
    {
        rtcReleaseScene(scene);
        rtcReleaseDevice(dev);
    }
    bsp_rival_embree(const bsp_rival_embree &) = delete;
    bsp_rival_embree &operator=(const bsp_rival_embree &) = delete;

    /* Fraction of the segment to the first triangle, 1 if none. */
    float ray1(const float a[3], const float b[3], float len) const
    {
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        RTCRayHit rh;
        rh.ray.org_x = a[0];
        rh.ray.org_y = a[1];
        rh.ray.org_z = a[2];
        rh.ray.dir_x = (b[0] - a[0]) / len;
        rh.ray.dir_y = (b[1] - a[1]) / len;
        rh.ray.dir_z = (b[2] - a[2]) / len;
        rh.ray.tnear = 0;
        rh.ray.tfar = len;
        rh.ray.time = 0;
        rh.ray.mask = 0xFFFFFFFFu;
        rh.ray.id = 0;
        rh.ray.flags = 0;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(scene, &ctx, &rh);
        return rh.hit.geomID == RTC_INVALID_GEOMETRY_ID ? 1.0f : rh.ray.tfar / len;
    }

    /* Segments [i, i + count) as one packet of N (count <= N). */
    template <int N, typename RH>
    void packet(const bsp_rival_segs &s, int i, int count, float *out, RH &rh,
                void (*fn)(const int *, RTCScene, RTCIntersectContext *, RH *)) const
    {
        alignas(64) int valid[N];
        for (int k = 0; k < N; k++) {
            int j = i + (k < count ? k : 0);
            const float *a = s.a[(size_t)j].data(), *b = s.b[(size_t)j].data();
            float len = s.len[(size_t)j];
            valid[k] = k < count ? -1 : 0;
            rh.ray.org_x[k] = a[0];
            rh.ray.org_y[k] = a[1];
            rh.ray.org_z[k] = a[2];
            rh.ray.dir_x[k] = (b[0] - a[0]) / len;
            rh.ray.dir_y[k] = (b[1] - a[1]) / len;
            rh.ray.dir_z[k] = (b[2] - a[2]) / len;
            rh.ray.tnear[k] = 0;
            rh.ray.tfar[k] = len;
            rh.ray.time[k] = 0;
            rh.ray.mask[k] = 0xFFFFFFFFu;
            rh.ray.id[k] = (unsigned)k;
            rh.ray.flags[k] = 0;
            rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
            rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
        }
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        fn(valid, scene, &ctx, &rh);
        for (int k = 0; k < count; k++)
            out[i + k] = rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID ? 1.0f
                                                                     : rh.ray.tfar[k] / s.len[(size_t)(i + k)];
    }
};

/* ---- Bullet ------------------------------------------------------------------ */

struct bsp_rival_bullet {
    btDefaultCollisionConfiguration config;
    btCollisionDispatcher dispatcher{&config};
    btDbvtBroadphase broadphase;
    btCollisionWorld world{&dispatcher, &broadphase, &config};
    std::vector<int> index;
    std::vector<float> vert;
    btTriangleIndexVertexArray *array = nullptr;
    btBvhTriangleMeshShape *shape = nullptr;
    btCollisionObject object;
    btBoxShape box{btVector3(16, 16, 28)};
    double build_s = 0;
    size_t bvh_bytes = 0;

    explicit bsp_rival_bullet(const bsp_rival_mesh &mesh)
        : index(mesh.tri.begin(), mesh.tri.end()), vert(mesh.v)
    {
        double t0 = bsp_rival_wall();
        array = new btTriangleIndexVertexArray((int)mesh.num_triangles(), index.data(), 3 * sizeof(int),
                                               (int)(vert.size() / 3), vert.data(), 3 * sizeof(float));
        shape = new btBvhTriangleMeshShape(array, true, true);
        object.setCollisionShape(shape);
        world.addCollisionObject(&object);
        world.updateAabbs();
        build_s = bsp_rival_wall() - t0;
        bvh_bytes = shape->getOptimizedBvh()->calculateSerializeBufferSize();
    }
    ~bsp_rival_bullet()
    {
        world.removeCollisionObject(&object);
        delete shape;
        delete array;
    }
    bsp_rival_bullet(const bsp_rival_bullet &) = delete;
    bsp_rival_bullet &operator=(const bsp_rival_bullet &) = delete;

    float ray(const float a[3], const float b[3])
    {
        btVector3 from(a[0], a[1], a[2]), to(b[0], b[1], b[2]);
        btCollisionWorld::ClosestRayResultCallback cb(from, to);
        world.rayTest(from, to, cb);
        return cb.hasHit() ? (float)cb.m_closestHitFraction : 1.0f;
    }

    /* The player box, origin-relative -16,-16,-24..16,16,32: its centre is
     * the origin + (0, 0, 4). */
    float sweep(const float a[3], const float b[3])
    {
        btTransform from(btQuaternion::getIdentity(), btVector3(a[0], a[1], a[2] + 4));
        btTransform to(btQuaternion::getIdentity(), btVector3(b[0], b[1], b[2] + 4));
        btCollisionWorld::ClosestConvexResultCallback cb(from.getOrigin(), to.getOrigin());
        world.convexSweepTest(&box, from, to, cb, 0);
        return cb.hasHit() ? (float)cb.m_closestHitFraction : 1.0f;
    }
};

/* ---- timing ------------------------------------------------------------------ */

/* One kind of query: fills out[i] (fraction, 1 = no hit) for [i0, i1). */
struct bsp_rival_kind {
    std::string engine; /* bsphull, embree, embree_packet4, bullet, ... */
    std::string unit;   /* lines, boxes, rays, sweeps */
    std::function<void(int, int, float *)> run;
    std::vector<float> result;
    double spent = 0, count = 0;
};

/* The kinds take turns over blocks of the segments, so that they see the
 * same machine; each runs every segment once (its results), then goes on
 * until it has spent min_time. */
void bsp_rival_time(std::vector<bsp_rival_kind> &kinds, int n, double min_time)
{
    const int block = 1000;
    std::vector<float> scratch((size_t)n);
    for (auto &k : kinds)
        k.result.assign((size_t)n, 1.0f);
    double sum = 0;
    for (int pass = 0;; pass++) {
        int busy = 0;
        for (int i0 = 0; i0 < n; i0 += block) {
            int i1 = std::min(i0 + block, n);
            for (auto &k : kinds) {
                if (pass > 0 && k.spent >= min_time)
                    continue;
                float *out = pass == 0 ? k.result.data() : scratch.data();
                double t0 = bsp_rival_now();
                k.run(i0, i1, out);
                k.spent += bsp_rival_now() - t0;
                k.count += i1 - i0;
                sum += out[i0];
                busy = 1;
            }
        }
        if (!busy)
            break;
    }
    bsp_rival_sink += sum;
}

double bsp_rival_median(std::vector<double> v)
{
    if (v.empty())
        return 0;
    std::nth_element(v.begin(), v.begin() + (long)(v.size() / 2), v.end());
    return v[v.size() / 2];
}

/* Hit / no hit agreement of `other` with bsphull's `ref`, and on hits of
 * both the median |fraction difference| and the same in units. */
void bsp_rival_agree(const std::string &prefix, const std::vector<float> &ref,
                     const std::vector<float> &other, const bsp_rival_segs &s)
{
    int agree = 0, only_ref = 0, only_other = 0;
    bool verbose = getenv("BSP_RIVAL_VERBOSE") != nullptr;
    std::vector<double> df, du;
    for (int i = 0; i < s.n; i++) {
        bool h0 = ref[(size_t)i] < 1.0f, h1 = other[(size_t)i] < 1.0f;
        agree += h0 == h1;
        if (h0 != h1 && verbose && only_ref + only_other < 5) {
            const float *a = s.a[(size_t)i].data(), *b = s.b[(size_t)i].data();
            fprintf(stderr, "%s: segment %d (%.9g %.9g %.9g) -> (%.9g %.9g %.9g): bsphull %.9g, other %.9g\n",
                    prefix.c_str(), i, a[0], a[1], a[2], b[0], b[1], b[2], ref[(size_t)i],
                    other[(size_t)i]);
        }
        only_ref += h0 && !h1;
        only_other += h1 && !h0;
        if (h0 && h1) {
            double d = fabs((double)ref[(size_t)i] - other[(size_t)i]);
            df.push_back(d);
            du.push_back(d * s.len[(size_t)i]);
        }
    }
    const char *p = prefix.c_str();
    printf("%s_agree=%.4f\n", p, (double)agree / s.n);
    printf("%s_hit_only_bsphull=%d segments\n", p, only_ref);
    printf("%s_hit_only_other=%d segments\n", p, only_other);
    printf("%s_median_dfraction=%.3g\n", p, bsp_rival_median(df));
    printf("%s_median_dunits=%.3g units\n", p, bsp_rival_median(du));
}

double bsp_rival_hit_rate(const std::vector<float> &f)
{
    size_t hits = 0;
    for (float x : f)
        hits += x < 1.0f;
    return (double)hits / (double)f.size();
}

/* Embree packets of N consecutive segments (the last one partly valid). */
template <int N, typename RH>
std::function<void(int, int, float *)>
bsp_rival_packets(const bsp_rival_segs &s, const bsp_rival_embree *em,
                  void (*fn)(const int *, RTCScene, RTCIntersectContext *, RH *))
{
    return [&s, em, fn](int i0, int i1, float *out) {
        RH rh; /* aligned: Embree's ray and hit members are RTC_ALIGN'ed */
        for (int i = i0; i < i1; i += N)
            em->packet<N>(s, i, std::min(N, i1 - i), out, rh, fn);
    };
}

/* The rivals of one mesh, and its name in the output ("" or "_facemesh"). */
struct bsp_rival_target {
    const char *mesh;
    bsp_rival_embree *embree; /* point rays */
    bsp_rival_bullet *bullet_point, *bullet_box;
    bool packets;
};

/* One query set (point hull: rays; player hull: box sweeps): bsphull and
 * every target's rivals timed in turns, then agreement with bsphull. */
void bsp_rival_set(const bsp_model *m, const bsp_rival_segs &s, int box, const char *len_name,
                   const std::vector<bsp_rival_target> &targets, double min_time)
{
    const bsp_hull *h0 = bsp_model_hull(m, 0, 0);
    std::vector<bsp_rival_kind> kinds;
    if (!box)
        kinds.push_back({"bsphull", "lines", [&s, m, h0](int i0, int i1, float *out) {
                             for (int i = i0; i < i1; i++)
                                 out[i] = bsp_trace_line(m, h0, s.a[(size_t)i].data(), s.b[(size_t)i].data())
                                              .fraction;
                         }, {}, 0, 0});
    else
        kinds.push_back({"bsphull", "boxes", [&s, m](int i0, int i1, float *out) {
                             for (int i = i0; i < i1; i++)
                                 out[i] = bsp_trace_box(m, 0, bsp_rival_player_mins, bsp_rival_player_maxs,
                                                        s.a[(size_t)i].data(), s.b[(size_t)i].data())
                                              .fraction;
                         }, {}, 0, 0});
    for (const bsp_rival_target &t : targets) {
        std::string mesh = t.mesh;
        if (!box) {
            bsp_rival_embree *em = t.embree;
            bsp_rival_bullet *bt = t.bullet_point;
            kinds.push_back({"embree" + mesh, "rays", [&s, em](int i0, int i1, float *out) {
                                 for (int i = i0; i < i1; i++)
                                     out[i] = em->ray1(s.a[(size_t)i].data(), s.b[(size_t)i].data(),
                                                       s.len[(size_t)i]);
                             }, {}, 0, 0});
            if (t.packets) {
                kinds.push_back({"embree_packet4" + mesh, "rays",
                                 bsp_rival_packets<4, RTCRayHit4>(s, em, rtcIntersect4), {}, 0, 0});
                kinds.push_back({"embree_packet8" + mesh, "rays",
                                 bsp_rival_packets<8, RTCRayHit8>(s, em, rtcIntersect8), {}, 0, 0});
                kinds.push_back({"embree_packet16" + mesh, "rays",
                                 bsp_rival_packets<16, RTCRayHit16>(s, em, rtcIntersect16), {}, 0, 0});
            }
            kinds.push_back({"bullet" + mesh, "rays", [&s, bt](int i0, int i1, float *out) {
                                 for (int i = i0; i < i1; i++)
                                     out[i] = bt->ray(s.a[(size_t)i].data(), s.b[(size_t)i].data());
                             }, {}, 0, 0});
        } else {
            bsp_rival_bullet *bt = t.bullet_box;
            kinds.push_back({"bullet" + mesh, "sweeps", [&s, bt](int i0, int i1, float *out) {
                                 for (int i = i0; i < i1; i++)
                                     out[i] = bt->sweep(s.a[(size_t)i].data(), s.b[(size_t)i].data());
                             }, {}, 0, 0});
        }
    }
    bsp_rival_time(kinds, s.n, min_time);

    const bsp_rival_kind &ref = kinds[0];
    double ref_rate = ref.count / ref.spent;
    for (const bsp_rival_kind &k : kinds)
        printf("e1m1_%s_%s_%s_per_s=%.0f /s\n", k.engine.c_str(), len_name, k.unit.c_str(),
               k.count / k.spent);
    printf("e1m1_bsphull_%s_%s_hit_rate=%.4f\n", len_name, box ? "player" : "point",
           bsp_rival_hit_rate(ref.result));
    for (size_t i = 1; i < kinds.size(); i++) {
        const bsp_rival_kind &k = kinds[i];
        std::string name = "e1m1_" + k.engine + "_" + len_name + "_" + k.unit;
        if (k.engine.compare(0, 13, "embree_packet") == 0) {
            /* a packet must give what single rays give */
            const bsp_rival_kind &single = kinds[1];
            int differ = 0;
            for (int j = 0; j < s.n; j++)
                differ += k.result[(size_t)j] != single.result[(size_t)j];
            printf("%s_differ_from_single=%d segments\n", name.c_str(), differ);
        } else {
            bsp_rival_agree(name, ref.result, k.result, s);
        }
        printf("e1m1_bsphull_over_%s_%s_%s=%.2f x\n", k.engine.c_str(), len_name, k.unit.c_str(),
               ref_rate / (k.count / k.spent));
    }
}

} // namespace

int main()
{
    /* Embree's advice for its kernels; nothing here comes near a denormal. */
    _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
    _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
    double min_time = 0.2 * bsp_rival_scale();
    size_t len = 0;
    char *text = bsp_test_read_file("data/e1m1.map", &len);
    if (!text) {
        fprintf(stderr, "rival: data/e1m1.map missing\n");
        return 1;
    }
    bsp_error err;
    bsp_rival_level lv;
    double t0 = bsp_rival_wall();
    lv.m = bsp_compile_map(text, len, nullptr, &err);
    double t1 = bsp_rival_wall();
    if (!lv.m) {
        fprintf(stderr, "rival: e1m1 compile failed: %s\n", err.message);
        free(text);
        return 1;
    }
    bsp_model_submodel_bounds(lv.m, 0, lv.mins, lv.maxs);
    printf("e1m1_bsphull_compile=%.3f s\n", t1 - t0);
    printf("e1m1_bsphull_model_bytes=%zu bytes\n", bsp_model_get_info(lv.m).bytes);

    bsp_brute *brute = bsp_brute_create(text, len);
    bsp_face_set *faces = bsp_faces_build(lv.m, text, len, &err);
    free(text);
    if (!brute || !faces) {
        fprintf(stderr, "rival: e1m1 %s failed: %s\n", brute ? "faces" : "brushes",
                brute ? err.message : "parse");
        bsp_brute_free(brute);
        bsp_faces_free(faces);
        bsp_model_free(lv.m);
        return 1;
    }
    bsp_rival_mesh point_mesh = bsp_rival_mesh_from_brushes(*brute, 0);
    bsp_rival_mesh box_mesh = bsp_rival_mesh_from_brushes(*brute, 1);
    bsp_rival_mesh face_mesh = bsp_rival_mesh_from_faces(*faces);
    bsp_brute_free(brute);
    bsp_faces_free(faces);
    printf("e1m1_mesh_point_triangles=%zu\n", point_mesh.num_triangles());
    printf("e1m1_mesh_box_triangles=%zu\n", box_mesh.num_triangles());
    printf("e1m1_facemesh_triangles=%zu\n", face_mesh.num_triangles());

    {
        bsp_rival_embree em(point_mesh), em_faces(face_mesh);
        bsp_rival_bullet bt_point(point_mesh), bt_box(box_mesh), bt_faces(face_mesh);
        printf("e1m1_embree_build=%.3f s\n", em.build_s);
        printf("e1m1_embree_bytes=%zu bytes\n", em.bytes);
        printf("e1m1_bullet_build=%.3f s\n", bt_point.build_s);
        printf("e1m1_bullet_bvh_bytes=%zu bytes\n", bt_point.bvh_bytes);
        std::vector<bsp_rival_target> targets = {
            {"", &em, &bt_point, &bt_box, true},
            {"_facemesh", &em_faces, &bt_faces, &bt_faces, false},
        };
        static const char *len_names[2] = {"short", "long"};
        for (int hi = 0; hi < 2; hi++) {
            const bsp_hull *h = bsp_model_hull(lv.m, 0, hi);
            for (int li = 0; li < 2; li++) {
                /* bench_trace.c's sets: 20000 segments, seed 1000 + 2 * hull + long */
                bsp_rival_segs s = bsp_rival_make_segs(lv, h, li, 20000, 1000 + (uint64_t)(2 * hi + li));
                bsp_rival_set(lv.m, s, hi, len_names[li], targets, min_time);
            }
        }
    }
    bsp_model_free(lv.m);
    return 0;
}
