/* What the video draws over the level: lines, hit markers, a translucent
 * box, and text in a small bitmap font of the demo's own (5x7 cells,
 * digits, capitals and a little punctuation). Legacy GL into the current
 * context, after scene_draw (same camera). */
#ifndef DEMO_OVERLAY_H
#define DEMO_OVERLAY_H

#include "render.h"

/* A segment a-b, width pixels wide. */
void overlay_line(const float a[3], const float b[3], const float rgb[3], float width);
/* A square marker of size pixels centred on where p projects. */
void overlay_marker(const float p[3], const float rgb[3], float size);
/* The faces of the box [mins, maxs] (world), blended with rgba[3]. */
void overlay_box(const float mins[3], const float maxs[3], const float rgba[4]);
/* Text with its top-left corner at window pixel (x, y) counted from the
 * top-left, each font pixel scale x scale; characters the font lacks are
 * drawn as blanks. Returns the width drawn in pixels. */
int overlay_text(const camera *cam, int x, int y, const char *s, int scale, const float rgb[3]);
/* 1 when the font has a glyph for c (space included). */
int overlay_has_glyph(char c);

#endif
