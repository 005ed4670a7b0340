/* Sweeps of any box against a submodel's collision brushes (model.h's
 * bsp_model_brush), and the box sweep's dispatch between compiled hulls
 * and brushes (bsp_trace_box_ex). Owned by brushtrace.c; trace.c keeps
 * the sweep through a compiled hull (bsp_trace_box_hull). */
#ifndef BSP_BRUSHTRACE_H
#define BSP_BRUSHTRACE_H

#include "model.h"

/* The box [mins, maxs] swept start -> end through hull h of the same
 * submodel, h compiled for a box whose mins corner the box's is placed on
 * (Quake's SV_HullForEntity offset; exact when the boxes are equal).
 * Arguments checked by the caller; o gives skin and blocking. */
bsp_trace bsp_trace_box_hull(const bsp_model *m, const bsp_hull *h, const float mins[3], const float start[3],
                             const float end[3], const bsp_trace_options *o);

/* The box [mins, maxs] swept start -> end against the brushes of
 * submodel (which has some: m->brush_roots[submodel] >= 0), exactly, with
 * bsp_trace_line's result rules. Arguments checked by the caller. */
bsp_trace bsp_brush_trace(const bsp_model *m, int submodel, const float mins[3], const float maxs[3],
                          const float start[3], const float end[3], float skin, uint32_t mask);

/* 1 when the box [p + mins, p + maxs] overlaps the inside of a brush of
 * submodel whose contents mask blocks (touching is not overlapping). */
int bsp_brush_box_blocked(const bsp_model *m, int submodel, const float mins[3], const float maxs[3],
                          const float p[3], uint32_t mask);

/* Whether submodel has collision brushes (a compiled .map or Quake 3 level
 * with store_brushes; never a Quake 1 import). */
static inline int bsp_model_has_brushes(const bsp_model *m, int submodel)
{
    return m->brush_roots && m->brush_roots[submodel] >= 0;
}

#endif
