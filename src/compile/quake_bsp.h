/* Quake-family compiled levels: the collision part of a BSP29 (id's
 * Quake), BSP2 and 2PSB (ericw-tools' and RMQ's large-map variants) or
 * BSP30 (Half-Life) file, decoded and validated into flat arrays. Owned by
 * quake_bsp.c; bsp_model_from_quake_bsp builds a model from it, and a bench
 * may walk the decoded clipnodes directly (Quake's own hull walk).
 *
 * Every lump offset, length and element count, and every index (plane,
 * child node, leaf, clipnode, model head node) is checked against the file
 * with its own message; nothing is read outside [bytes, bytes + len). */
#ifndef BSP_QUAKE_BSP_H
#define BSP_QUAKE_BSP_H

#include "bsphull_compile.h"
#include "model.h"

#include <stddef.h>
#include <stdint.h>

#define BSP_QUAKE_BSP29 29
#define BSP_QUAKE_BSP30 30
#define BSP_QUAKE_BSP2 2   /* magic "BSP2": 32-bit indices, float bounds */
#define BSP_QUAKE_2PSB 102 /* magic "2PSB": 32-bit indices, short bounds */

#define BSP_QUAKE_NUM_LUMPS 15
#define BSP_QUAKE_HEADER_SIZE (4 + BSP_QUAKE_NUM_LUMPS * 8)
#define BSP_QUAKE_LUMP_ENTITIES 0
#define BSP_QUAKE_LUMP_PLANES 1
#define BSP_QUAKE_LUMP_NODES 5
#define BSP_QUAKE_LUMP_CLIPNODES 9
#define BSP_QUAKE_LUMP_LEAFS 10
#define BSP_QUAKE_LUMP_MODELS 14
#define BSP_QUAKE_MAX_HULLS 4 /* dmodel_t headnode[4] */

/* Quake's extra leaf contents (bspfile.h): ORIGIN, CLIP and the currents,
 * which the engine reads as water (SV_PointContents in world.c). */
#define BSP_QUAKE_CONTENTS_ORIGIN (-7)
#define BSP_QUAKE_CONTENTS_CLIP (-8)
#define BSP_QUAKE_CONTENTS_CURRENT_0 (-9)
#define BSP_QUAKE_CONTENTS_CURRENT_DOWN (-14)

typedef struct bsp_quake_plane {
    float normal[3];
    float dist; /* front: dot(normal, p) - dist >= 0 */
    int32_t type;
} bsp_quake_plane;

/* A point-hull node: child >= 0 a node, < 0 the leaf -(child + 1). */
typedef struct bsp_quake_node {
    int32_t plane;
    int32_t child[2];
} bsp_quake_node;

/* A clipnode of a box hull: child >= 0 a clipnode, < 0 Quake contents. */
typedef struct bsp_quake_clipnode {
    int32_t plane;
    int32_t child[2];
} bsp_quake_clipnode;

typedef struct bsp_quake_model {
    float mins[3], maxs[3];
    float origin[3];
    int32_t headnode[BSP_QUAKE_MAX_HULLS]; /* [0] node (< 0: leaf -(h + 1)), [1..] clipnode (< 0: contents) */
} bsp_quake_model;

typedef struct bsp_quake_bsp {
    int format;    /* BSP_QUAKE_BSP29 / _BSP30 / _BSP2 / _2PSB */
    int num_hulls; /* 3 (Quake) or 4 (Half-Life), the point hull included */
    float hull_mins[BSP_QUAKE_MAX_HULLS][3], hull_maxs[BSP_QUAKE_MAX_HULLS][3];
    size_t num_planes, num_nodes, num_leaves, num_clipnodes, num_models;
    bsp_quake_plane *planes;
    bsp_quake_node *nodes;
    int32_t *leaf_contents; /* [num_leaves] Quake contents as stored */
    bsp_quake_clipnode *clipnodes;
    bsp_quake_model *models;
} bsp_quake_bsp;

/* Name of a format ("BSP29", "BSP2", "2PSB", "BSP30"); never NULL. */
const char *bsp_quake_format_name(int format);
/* 1 when the first bytes are a Quake-family BSP's version or magic. */
int bsp_quake_bsp_detect(const void *bytes, size_t len);

/* Decodes and checks the lumps; on failure returns the status (BSP_ERR_MAGIC
 * / _VERSION unknown format, _TRUNCATED header or lump beyond the file,
 * _HEADER lump length not a whole number of records or no models, _PLANE,
 * _NODE index out of range, _CONTENTS unknown leaf or clipnode contents,
 * _HULL bad model bounds or head node, _NOMEM, _ARGUMENT) with a message
 * naming the lump and record, and leaves *out empty. */
int bsp_quake_bsp_read(const void *bytes, size_t len, bsp_quake_bsp *out, bsp_error *err);
void bsp_quake_bsp_free(bsp_quake_bsp *q);

/* The model of a decoded file: submodel i is the file's model i, hull h its
 * hull h with the format's box (Quake: point, -16,-16,-24:16,16,32,
 * -32,-32,-24:32,32,64; Half-Life adds -16,-16,-18:16,16,18 as hull 3, and
 * its hull 1 is -16,-16,-36:16,16,36, hull 2 -32,-32,-32:32,32,32). Trees
 * are read from their head nodes; a node reached twice is copied, a tree
 * deeper than BSP_MAX_DEPTH (also a cycle) is BSP_ERR_DEPTH. */
bsp_model *bsp_quake_bsp_model(const bsp_quake_bsp *q, bsp_error *err);

#endif
