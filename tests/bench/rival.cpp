/* bsphull beside Embree (ray tracing), Bullet (collision) and Quake's own
 * hull check, one core, thread CPU time, on three levels: E1M1 (from its
 * .map), a generated 3,000-brush level and a generated terrain
 * (tests/support/levelgen.c), on the query sets of bench_trace.c: short
 * segments of 1-40 units from random free points and long ones between two
 * random free points, generated with the same seeds and the same free-point
 * test. The level's name starts every output name.
 *
 * The level as triangles, two ways:
 * - "mesh": every side of every world brush that blocks, as a fan (brute.h's
 *   polytopes: vertices of plane triples, grouped by plane). A segment from
 *   a free point enters solid exactly where it first crosses one of these
 *   polygons, so this is the same solid the hulls are compiled from: point
 *   rays against the brushes that are solid or sky in the point hull; box
 *   sweeps against those solid in box hulls (solid, sky and clip).
 * - "facemesh" (E1M1 only): the level's visible faces (bsp_faces_build,
 *   world faces of solid and sky brushes), the render mesh, which a game
 *   might hand to a physics engine. It has no clip brushes and, the level
 *   being sealed, no faces looking into the void: a segment starting in
 *   the void outside the rooms (the free points fill the level's bounding
 *   box) passes through the outer side of a wall and meets its inner face,
 *   or nothing.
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
 * Quake (E1M1): SV_RecursiveHullCheck (quake_hull.c) on the hulls ericw-tools'
 * qbsp compiled into tests/data/e1m1.bsp (hull 0 from its nodes and leaf
 * contents, hull 1 its clipnodes), beside bsp_trace_line / bsp_trace_box on
 * the model imported from that file and on bsphull's own compile of the
 * .map, on segments that start free in all of them (qbsp fills the void
 * outside the level, so they start inside it).
 *
 * The world: the moving spheres of bench_world.c (spheregrid.h, 10,000 of
 * radius 4-48, starting in the level's empty space), one frame = insert
 * every sphere and find every overlapping pair: bsp_world (begin_frame,
 * insert_many, pairs), the uniform grid of spheregrid.c, and Bullet's
 * btDbvtBroadphase used as a game uses it (setAabb of every proxy, then
 * calculateOverlappingPairs, then the sphere test over its box pairs).
 * Medians over frames; the three must find the same pairs.
 *
 * Prints name=value unit lines. BSP_BENCH_SCALE (default 1) scales the
 * time spent per measurement; BSP_RIVAL_LEVELS ("e1m1", "gen", "terrain",
 * default all) picks levels, BSP_RIVAL_PARTS ("rays": rays, sweeps and
 * Quake's hull check; "world"; default both) the parts run on each; with
 * BSP_RIVAL_VERBOSE set, the first few
 * segments where a rival and bsphull disagree on hit / no hit go to stderr. */
#include "bsphull.h"
#include "bsphull_compile.h"
extern "C" {
#include "brute.h"
#include "levelgen.h"
#include "testutil.h"
}
#include "quake_hull.h"
#include "spheregrid.h"

#include <embree3/rtcore.h>

#include <btBulletCollisionCommon.h>
#include <BulletCollision/BroadphaseCollision/btDbvtBroadphase.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <functional>
#include <memory>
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
    std::string name;
    bsp_model *m = nullptr;
    float mins[3], maxs[3];
};

int bsp_rival_free_at(const bsp_model *m, const bsp_hull *h, const float p[3])
{
    int c = bsp_point_contents(m, h, p);
    return c != BSP_CONTENTS_SOLID && c != BSP_CONTENTS_SKY;
}

/* Where a segment may start: free in every hull of the list. */
using bsp_rival_free_fn = std::function<bool(const float *)>;

bsp_rival_free_fn bsp_rival_free_in(const bsp_model *m, const bsp_hull *h)
{
    const bsp_hull *h0 = bsp_model_hull(m, 0, 0);
    return [m, h, h0](const float *p) { return bsp_rival_free_at(m, h, p) && bsp_rival_free_at(m, h0, p); };
}

void bsp_rival_free_point(const float lo[3], const float hi[3], const bsp_rival_free_fn &free_at,
                          bsp_test_rng *r, float p[3])
{
    for (int tries = 0; tries < 100000; tries++) {
        for (int a = 0; a < 3; a++)
            p[a] = (float)bsp_test_rng_uniform(r, lo[a], hi[a]);
        if (free_at(p))
            return;
    }
}

struct bsp_rival_segs {
    std::vector<std::array<float, 3>> a, b;
    std::vector<float> len;
    int n = 0;
};

/* Short: 1-40 units in a random direction; long: between two free points. */
bsp_rival_segs bsp_rival_make_segs(const float lo[3], const float hi[3], const bsp_rival_free_fn &free_at,
                                   int longs, int n, uint64_t seed)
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
        bsp_rival_free_point(lo, hi, free_at, &r, a);
        if (longs) {
            bsp_rival_free_point(lo, hi, free_at, &r, b);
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
void bsp_rival_set(const char *level, const bsp_model *m, const bsp_rival_segs &s, int box,
                   const char *len_name, const std::vector<bsp_rival_target> &targets, double min_time)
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
        printf("%s_%s_%s_%s_per_s=%.0f /s\n", level, k.engine.c_str(), len_name, k.unit.c_str(),
               k.count / k.spent);
    printf("%s_bsphull_%s_%s_hit_rate=%.4f\n", level, len_name, box ? "player" : "point",
           bsp_rival_hit_rate(ref.result));
    for (size_t i = 1; i < kinds.size(); i++) {
        const bsp_rival_kind &k = kinds[i];
        std::string name = std::string(level) + "_" + k.engine + "_" + len_name + "_" + k.unit;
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
        printf("%s_bsphull_over_%s_%s_%s=%.2f x\n", level, k.engine.c_str(), len_name, k.unit.c_str(),
               ref_rate / (k.count / k.spent));
    }
}

/* ---- Quake's hull check (E1M1) ------------------------------------------------ */

/* One of the three: a Quake hull walk or a bsphull model's sweep. */
float bsp_rival_sweep(const bsp_model *m, int box, const float a[3], const float b[3])
{
    if (box)
        return bsp_trace_box(m, 0, bsp_rival_player_mins, bsp_rival_player_maxs, a, b).fraction;
    return bsp_trace_line(m, bsp_model_hull(m, 0, 0), a, b).fraction;
}

void bsp_rival_quake(const bsp_rival_level &lv, double min_time)
{
    char msg[256];
    bsp_qh_level *qh = bsp_qh_load("data/e1m1.bsp", msg);
    size_t len = 0;
    char *bytes = bsp_test_read_file("data/e1m1.bsp", &len);
    bsp_error err;
    bsp_model *mi = bytes ? bsp_model_from_quake_bsp(bytes, len, &err) : nullptr;
    free(bytes);
    if (!qh || !mi) {
        fprintf(stderr, "rival: data/e1m1.bsp: %s\n", qh ? (bytes ? err.message : "unreadable") : msg);
        bsp_qh_free(qh);
        bsp_model_free(mi);
        return;
    }
    for (int h = 0; h < 2; h++)
        printf("e1m1_quake_hull%d_nodes=%zu\n", h, bsp_qh_hull_nodes(qh, h));
    static const char *len_names[2] = {"short", "long"};
    for (int hi = 0; hi < 2; hi++) {
        const bsp_model *mm = lv.m;
        const bsp_hull *hm = bsp_model_hull(mm, 0, hi), *him = bsp_model_hull(mi, 0, hi);
        bsp_rival_free_fn in_map = bsp_rival_free_in(mm, hm), in_import = bsp_rival_free_in(mi, him);
        bsp_rival_free_fn in_all = [&](const float *p) {
            return in_map(p) && in_import(p) && bsp_qh_contents(qh, hi, p) != BSP_CONTENTS_SOLID;
        };
        for (int li = 0; li < 2; li++) {
            bsp_rival_segs s = bsp_rival_make_segs(lv.mins, lv.maxs, in_all, li, 20000, 3000 + (uint64_t)(2 * hi + li));
            const char *unit = hi ? "boxes" : "lines";
            std::vector<bsp_rival_kind> kinds;
            kinds.push_back({"quake", unit, [&s, qh, hi](int i0, int i1, float *out) {
                                 for (int i = i0; i < i1; i++)
                                     out[i] = bsp_qh_trace_line(qh, hi, s.a[(size_t)i].data(), s.b[(size_t)i].data())
                                                  .fraction;
                             }, {}, 0, 0});
            kinds.push_back({"bsphull_import", unit, [&s, mi, hi](int i0, int i1, float *out) {
                                 for (int i = i0; i < i1; i++)
                                     out[i] = bsp_rival_sweep(mi, hi, s.a[(size_t)i].data(), s.b[(size_t)i].data());
                             }, {}, 0, 0});
            kinds.push_back({"bsphull_map", unit, [&s, mm, hi](int i0, int i1, float *out) {
                                 for (int i = i0; i < i1; i++)
                                     out[i] = bsp_rival_sweep(mm, hi, s.a[(size_t)i].data(), s.b[(size_t)i].data());
                             }, {}, 0, 0});
            bsp_rival_time(kinds, s.n, min_time);
            const char *hull = hi ? "player" : "point";
            double q_rate = kinds[0].count / kinds[0].spent;
            for (const bsp_rival_kind &k : kinds)
                printf("e1m1_%s_%s_%s_per_s=%.0f /s\n", k.engine.c_str(), len_names[li], hi ? "quake_boxes" : "quake_lines",
                       k.count / k.spent);
            printf("e1m1_quake_%s_%s_hit_rate=%.4f\n", len_names[li], hull, bsp_rival_hit_rate(kinds[0].result));
            for (size_t i = 1; i < kinds.size(); i++) {
                const bsp_rival_kind &k = kinds[i];
                std::string name = "e1m1_" + k.engine + "_vs_quake_" + len_names[li] + "_" + hull;
                bsp_rival_agree(name, k.result, kinds[0].result, s);
                printf("e1m1_%s_over_quake_%s_%s=%.2f x\n", k.engine.c_str(), len_names[li], hull,
                       k.count / k.spent / q_rate);
            }
        }
    }
    bsp_model_free(mi);
    bsp_qh_free(qh);
}

/* ---- the world ------------------------------------------------------------------ */

void bsp_rival_world(const bsp_rival_level &lv, size_t n, int frames)
{
    const char *name = lv.name.c_str();
    bsp_error err;
    bsp_world *w = bsp_world_create(lv.m, bsp_model_hull(lv.m, 0, 0), &err);
    bsp_sphere_grid g;
    if (!w || bsp_sphere_grid_init(&g, lv.mins, lv.maxs, 48.0f, n) != 0) {
        fprintf(stderr, "rival: %s world: %s\n", name, w ? "out of memory" : err.message);
        bsp_world_free(w);
        return;
    }
    std::vector<bsp_scene_obj> o(n);
    bsp_scene_make(o.data(), n, lv.mins, lv.maxs, lv.m, 1234 + n);
    std::vector<uint32_t> ids(n);
    std::vector<float> xyz(3 * n), radii(n);
    std::vector<bsp_world_pair> pairs(8 * n);
    for (size_t i = 0; i < n; i++)
        ids[i] = (uint32_t)i;

    btDefaultCollisionConfiguration config;
    btCollisionDispatcher dispatcher(&config);
    btDbvtBroadphase dbvt;
    std::vector<btBroadphaseProxy *> proxies(n);
    auto aabb = [&](size_t i, btVector3 &lo, btVector3 &hi) {
        lo = btVector3(o[i].c[0] - o[i].r, o[i].c[1] - o[i].r, o[i].c[2] - o[i].r);
        hi = btVector3(o[i].c[0] + o[i].r, o[i].c[1] + o[i].r, o[i].c[2] + o[i].r);
    };
    for (size_t i = 0; i < n; i++) {
        btVector3 lo, hi;
        aabb(i, lo, hi);
        proxies[i] = dbvt.createProxy(lo, hi, SPHERE_SHAPE_PROXYTYPE, (void *)(uintptr_t)i, 1, -1, &dispatcher);
    }
    std::vector<double> t_world, t_grid, t_dbvt;
    size_t world_pairs = 0, grid_pairs = 0, dbvt_pairs = 0, refs = 0;
    for (int f = -2; f < frames; f++) { /* two warm-up frames */
        bsp_scene_step(o.data(), n, lv.mins, lv.maxs);
        for (size_t i = 0; i < n; i++) {
            memcpy(&xyz[3 * i], o[i].c, sizeof o[i].c);
            radii[i] = o[i].r;
        }
        double t0 = bsp_rival_now();
        bsp_world_begin_frame(w);
        bsp_world_insert_many(w, ids.data(), xyz.data(), radii.data(), n, nullptr);
        bsp_world_count c = bsp_world_pairs(w, pairs.data(), pairs.size());
        double t1 = bsp_rival_now();
        size_t gp = bsp_sphere_grid_pairs(&g, o.data(), n);
        double t2 = bsp_rival_now();
        for (size_t i = 0; i < n; i++) {
            btVector3 lo, hi;
            aabb(i, lo, hi);
            dbvt.setAabb(proxies[i], lo, hi, &dispatcher);
        }
        dbvt.calculateOverlappingPairs(&dispatcher);
        btOverlappingPairCache *cache = dbvt.getOverlappingPairCache();
        const btBroadphasePair *bp = cache->getOverlappingPairArrayPtr();
        int np = cache->getNumOverlappingPairs();
        size_t dp = 0;
        for (int k = 0; k < np; k++) {
            const bsp_scene_obj &a = o[(uintptr_t)bp[k].m_pProxy0->m_clientObject];
            const bsp_scene_obj &b = o[(uintptr_t)bp[k].m_pProxy1->m_clientObject];
            float dx = a.c[0] - b.c[0], dy = a.c[1] - b.c[1], dz = a.c[2] - b.c[2], r = a.r + b.r;
            dp += dx * dx + dy * dy + dz * dz <= r * r;
        }
        double t3 = bsp_rival_now();
        if (f >= 0) {
            t_world.push_back(t1 - t0);
            t_grid.push_back(t2 - t1);
            t_dbvt.push_back(t3 - t2);
        }
        world_pairs = c.total;
        grid_pairs = gp;
        dbvt_pairs = dp;
        refs = bsp_world_get_info(w).num_references;
    }
    double tw = bsp_rival_median(t_world), tg = bsp_rival_median(t_grid), td = bsp_rival_median(t_dbvt);
    printf("%s_world_n%zu_pairs=%zu count\n", name, n, world_pairs);
    printf("%s_world_n%zu_refs_per_object=%.3f ratio\n", name, n, (double)refs / (double)n);
    printf("%s_world_n%zu_bsp_world_frame=%.3f ms\n", name, n, tw * 1e3);
    printf("%s_world_n%zu_grid_frame=%.3f ms\n", name, n, tg * 1e3);
    printf("%s_world_n%zu_dbvt_frame=%.3f ms\n", name, n, td * 1e3);
    printf("%s_world_n%zu_bsp_world_over_grid=%.2f x\n", name, n, tg / tw);
    printf("%s_world_n%zu_bsp_world_over_dbvt=%.2f x\n", name, n, td / tw);
    if (grid_pairs != world_pairs || dbvt_pairs != world_pairs) {
        fprintf(stderr, "rival: %s world: %zu pairs, grid %zu, dbvt %zu\n", name, world_pairs, grid_pairs,
                dbvt_pairs);
        exit(1);
    }
    for (size_t i = 0; i < n; i++)
        dbvt.destroyProxy(proxies[i], &dispatcher);
    bsp_sphere_grid_free(&g);
    bsp_world_free(w);
}

/* ---- levels ----------------------------------------------------------------------- */

int bsp_rival_want(const char *name)
{
    const char *s = getenv("BSP_RIVAL_LEVELS");
    return !s || strstr(s, name) != nullptr;
}

int bsp_rival_want_part(const char *part)
{
    const char *s = getenv("BSP_RIVAL_PARTS");
    return !s || strstr(s, part) != nullptr;
}

/* Every rival on one level (its .map text): rays and sweeps, then the world. */
void bsp_rival_level_run(const char *name, const char *text, size_t len, bool with_faces, double min_time)
{
    bsp_error err;
    bsp_rival_level lv;
    lv.name = name;
    bsp_compile_options opt = bsp_default_compile_options();
    opt.splitter = bsp_bench_splitter();
    double t0 = bsp_rival_wall();
    lv.m = bsp_compile_map(text, len, &opt, &err);
    double t1 = bsp_rival_wall();
    if (!lv.m) {
        fprintf(stderr, "rival: %s compile failed: %s\n", name, err.message);
        return;
    }
    bsp_model_submodel_bounds(lv.m, 0, lv.mins, lv.maxs);
    printf("%s_bsphull_splitter=%s\n", name, bsp_bench_splitter_name());
    printf("%s_bsphull_compile=%.3f s\n", name, t1 - t0);
    printf("%s_bsphull_model_bytes=%zu bytes\n", name, bsp_model_get_info(lv.m).bytes);
    if (!bsp_rival_want_part("rays")) {
        if (bsp_rival_want_part("world"))
            bsp_rival_world(lv, 10000, 30);
        bsp_model_free(lv.m);
        return;
    }

    bsp_brute *brute = bsp_brute_create(text, len);
    bsp_face_set *faces = with_faces ? bsp_faces_build(lv.m, text, len, &err) : nullptr;
    if (!brute || (with_faces && !faces)) {
        fprintf(stderr, "rival: %s %s failed: %s\n", name, brute ? "faces" : "brushes",
                brute ? err.message : "parse");
        bsp_brute_free(brute);
        bsp_faces_free(faces);
        bsp_model_free(lv.m);
        return;
    }
    bsp_rival_mesh point_mesh = bsp_rival_mesh_from_brushes(*brute, 0);
    bsp_rival_mesh box_mesh = bsp_rival_mesh_from_brushes(*brute, 1);
    bsp_rival_mesh face_mesh = faces ? bsp_rival_mesh_from_faces(*faces) : bsp_rival_mesh();
    bsp_brute_free(brute);
    bsp_faces_free(faces);
    printf("%s_mesh_point_triangles=%zu\n", name, point_mesh.num_triangles());
    printf("%s_mesh_box_triangles=%zu\n", name, box_mesh.num_triangles());
    if (with_faces)
        printf("%s_facemesh_triangles=%zu\n", name, face_mesh.num_triangles());
    {
        bsp_rival_embree em(point_mesh);
        bsp_rival_bullet bt_point(point_mesh), bt_box(box_mesh);
        printf("%s_embree_build=%.3f s\n", name, em.build_s);
        printf("%s_embree_bytes=%zu bytes\n", name, em.bytes);
        printf("%s_bullet_build=%.3f s\n", name, bt_point.build_s);
        printf("%s_bullet_bvh_bytes=%zu bytes\n", name, bt_point.bvh_bytes);
        std::vector<bsp_rival_target> targets = {{"", &em, &bt_point, &bt_box, true}};
        std::unique_ptr<bsp_rival_embree> em_faces;
        std::unique_ptr<bsp_rival_bullet> bt_faces;
        if (with_faces) {
            em_faces.reset(new bsp_rival_embree(face_mesh));
            bt_faces.reset(new bsp_rival_bullet(face_mesh));
            targets.push_back({"_facemesh", em_faces.get(), bt_faces.get(), bt_faces.get(), false});
        }
        static const char *len_names[2] = {"short", "long"};
        for (int hi = 0; hi < 2; hi++) {
            const bsp_hull *h = bsp_model_hull(lv.m, 0, hi);
            for (int li = 0; li < 2; li++) {
                /* bench_trace.c's sets: 20000 segments, seed 1000 + 2 * hull + long */
                bsp_rival_segs s = bsp_rival_make_segs(lv.mins, lv.maxs, bsp_rival_free_in(lv.m, h), li, 20000,
                                                       1000 + (uint64_t)(2 * hi + li));
                bsp_rival_set(name, lv.m, s, hi, len_names[li], targets, min_time);
            }
        }
    }
    if (strcmp(name, "e1m1") == 0)
        bsp_rival_quake(lv, min_time);
    if (bsp_rival_want_part("world"))
        bsp_rival_world(lv, 10000, 30);
    bsp_model_free(lv.m);
}

} // namespace

int main()
{
    /* Embree's advice for its kernels; nothing here comes near a denormal. */
    _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
    _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
    double min_time = 0.2 * bsp_rival_scale();
    size_t len = 0;
    if (bsp_rival_want("e1m1")) {
        char *text = bsp_test_read_file("data/e1m1.map", &len);
        if (!text) {
            fprintf(stderr, "rival: data/e1m1.map missing\n");
            return 1;
        }
        bsp_rival_level_run("e1m1", text, len, true, min_time);
        free(text);
    }
    if (bsp_rival_want("gen")) {
        /* bench_trace.c's generated level */
        bsp_levelgen_options o = bsp_levelgen_defaults();
        o.num_brushes = 3000;
        o.extent = 4096;
        o.num_entities = 0;
        char *text = bsp_levelgen(2024, &o, &len);
        if (text)
            bsp_rival_level_run("gen3000", text, len, false, min_time);
        free(text);
    }
    if (bsp_rival_want("terrain")) {
        /* a terrain as Quake 3 terrain converts: 32 x 32 quads, walls, wedges */
        bsp_terrain_options to = bsp_terrain_defaults();
        to.cells = 32;
        to.num_walls = 12;
        to.num_wedges = 8;
        char *text = bsp_levelgen_terrain(4646, &to, &len);
        if (text)
            bsp_rival_level_run("terrain", text, len, false, min_time);
        free(text);
    }
    return 0;
}
