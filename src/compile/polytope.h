/* The faces of a convex polytope given by its planes, in time near-linear
 * in the planes: incremental half-space intersection on a half-edge
 * structure (polytope.c). Used by bsp_brush_make_faces (brush.c), which
 * clips each face by every other side instead when this reports the
 * planes degenerate. */
#ifndef BSP_POLYTOPE_H
#define BSP_POLYTOPE_H

#include "brush.h"

/* bsp_polytope_faces: planes meet in a way the half-edge structure does
 * not represent as per-face clipping would (a plane within eps of a whole
 * face, a face left lying in the new plane, an inconsistent cut); nothing
 * is returned and the caller clips face by face. */
#define BSP_POLYTOPE_DEGENERATE 1

/* Intersects the half-spaces behind planes[0, n) (unit normals pointing
 * out) within a cube of half size max(BSP_BASE_WINDING_SIZE, 2 max |dist|)
 * around the origin, with a thick plane of eps: a vertex within eps of a
 * new plane stays and is on it. faces[i] (n entries) becomes plane i's
 * face, counter-clockwise seen from the front, or NULL when the plane does
 * not touch the polytope by more than eps. Vertices are shared: a corner
 * has the same coordinates in every face around it. Where the polytope
 * meets the cube (an unbounded brush) its faces end at the cube. *width
 * (may be NULL) gets the least depth of the polytope behind any plane
 * that has a face (HUGE_VAL when none). Returns BSP_OK,
 * BSP_POLYTOPE_DEGENERATE or BSP_ERR_NOMEM (faces all NULL then). */
int bsp_polytope_faces(const bsp_dplane *planes, int n, double eps, bsp_winding **faces, double *width);

#endif
