/* Overlays (overlay.h). The font is drawn as one quad per lit font pixel
 * in a pixel-exact orthographic projection, so text lands on whole pixels
 * and is the same bytes on every run. */
#include "overlay.h"

#include <GL/gl.h>
#include <string.h>

/* 5x7 glyphs, one byte per row, bit 4 the leftmost column. */
typedef struct glyph {
    char c;
    unsigned char rows[7];
} glyph;

static const glyph font[] = {
    {' ', {0, 0, 0, 0, 0, 0, 0}},
    {'0', {0x0e, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0e}},
    {'1', {0x04, 0x0c, 0x04, 0x04, 0x04, 0x04, 0x0e}},
    {'2', {0x0e, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1f}},
    {'3', {0x1f, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0e}},
    {'4', {0x02, 0x06, 0x0a, 0x12, 0x1f, 0x02, 0x02}},
    {'5', {0x1f, 0x10, 0x1e, 0x01, 0x01, 0x11, 0x0e}},
    {'6', {0x06, 0x08, 0x10, 0x1e, 0x11, 0x11, 0x0e}},
    {'7', {0x1f, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08}},
    {'8', {0x0e, 0x11, 0x11, 0x0e, 0x11, 0x11, 0x0e}},
    {'9', {0x0e, 0x11, 0x11, 0x0f, 0x01, 0x02, 0x0c}},
    {'.', {0, 0, 0, 0, 0, 0x0c, 0x0c}},
    {':', {0, 0x0c, 0x0c, 0, 0x0c, 0x0c, 0}},
    {'-', {0, 0, 0, 0x1f, 0, 0, 0}},
    {'/', {0x01, 0x01, 0x02, 0x04, 0x08, 0x10, 0x10}},
    {'A', {0x0e, 0x11, 0x11, 0x1f, 0x11, 0x11, 0x11}},
    {'B', {0x1e, 0x11, 0x11, 0x1e, 0x11, 0x11, 0x1e}},
    {'C', {0x0e, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0e}},
    {'D', {0x1c, 0x12, 0x11, 0x11, 0x11, 0x12, 0x1c}},
    {'E', {0x1f, 0x10, 0x10, 0x1e, 0x10, 0x10, 0x1f}},
    {'F', {0x1f, 0x10, 0x10, 0x1e, 0x10, 0x10, 0x10}},
    {'G', {0x0e, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0f}},
    {'H', {0x11, 0x11, 0x11, 0x1f, 0x11, 0x11, 0x11}},
    {'I', {0x0e, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0e}},
    {'K', {0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11}},
    {'L', {0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1f}},
    {'M', {0x11, 0x1b, 0x15, 0x15, 0x11, 0x11, 0x11}},
    {'N', {0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11}},
    {'O', {0x0e, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0e}},
    {'P', {0x1e, 0x11, 0x11, 0x1e, 0x10, 0x10, 0x10}},
    {'Q', {0x0e, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0d}},
    {'R', {0x1e, 0x11, 0x11, 0x1e, 0x14, 0x12, 0x11}},
    {'S', {0x0f, 0x10, 0x10, 0x0e, 0x01, 0x01, 0x1e}},
    {'T', {0x1f, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04}},
    {'U', {0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0e}},
    {'V', {0x11, 0x11, 0x11, 0x11, 0x11, 0x0a, 0x04}},
    {'W', {0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0a}},
    {'X', {0x11, 0x11, 0x0a, 0x04, 0x0a, 0x11, 0x11}},
    {'Y', {0x11, 0x11, 0x11, 0x0a, 0x04, 0x04, 0x04}},
};

static const glyph *find_glyph(char c)
{
    for (size_t i = 0; i < sizeof font / sizeof font[0]; i++)
        if (font[i].c == c)
            return &font[i];
    return NULL;
}

int overlay_has_glyph(char c)
{
    return find_glyph(c) != NULL;
}

void overlay_line(const float a[3], const float b[3], const float rgb[3], float width)
{
    glLineWidth(width);
    glColor4f(rgb[0], rgb[1], rgb[2], 1);
    glBegin(GL_LINES);
    glVertex3fv(a);
    glVertex3fv(b);
    glEnd();
    glLineWidth(1);
}

void overlay_marker(const float p[3], const float rgb[3], float size)
{
    glPointSize(size);
    glColor4f(rgb[0], rgb[1], rgb[2], 1);
    glBegin(GL_POINTS);
    glVertex3fv(p);
    glEnd();
    glPointSize(1);
}

void overlay_box(const float mins[3], const float maxs[3], const float rgba[4])
{
    /* the eight corners, bit q of i picking maxs on axis q */
    float c[8][3];
    for (int i = 0; i < 8; i++)
        for (int q = 0; q < 3; q++)
            c[i][q] = (i >> q) & 1 ? maxs[q] : mins[q];
    static const int quads[6][4] = {{0, 2, 6, 4}, {1, 5, 7, 3}, {0, 4, 5, 1},
                                    {2, 3, 7, 6}, {0, 1, 3, 2}, {4, 6, 7, 5}};
    static const float normals[6][3] = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};
    for (int f = 0; f < 6; f++) {
        float v[12];
        for (int k = 0; k < 4; k++)
            memcpy(v + 3 * k, c[quads[f][k]], 3 * sizeof(float));
        render_polygon(v, 4, normals[f], rgba);
    }
}

int overlay_text(const camera *cam, int x, int y, const char *s, int scale, const float rgb[3])
{
    glMatrixMode(GL_PROJECTION);
    glPushMatrix();
    glLoadIdentity();
    /* window pixels, y down from the top */
    glOrtho(0, cam->width, cam->height, 0, -1, 1);
    glMatrixMode(GL_MODELVIEW);
    glPushMatrix();
    glLoadIdentity();
    int fog = glIsEnabled(GL_FOG), depth = glIsEnabled(GL_DEPTH_TEST);
    glDisable(GL_FOG);
    glDisable(GL_DEPTH_TEST);
    glColor4f(rgb[0], rgb[1], rgb[2], 1);
    int pen = x;
    glBegin(GL_QUADS);
    for (const char *p = s; *p; p++) {
        const glyph *g = find_glyph(*p);
        for (int r = 0; g && r < 7; r++)
            for (int col = 0; col < 5; col++) {
                if (!(g->rows[r] >> (4 - col) & 1))
                    continue;
                float x0 = (float)(pen + col * scale), y0 = (float)(y + r * scale);
                glVertex2f(x0, y0);
                glVertex2f(x0, y0 + (float)scale);
                glVertex2f(x0 + (float)scale, y0 + (float)scale);
                glVertex2f(x0 + (float)scale, y0);
            }
        pen += 6 * scale;
    }
    glEnd();
    if (fog)
        glEnable(GL_FOG);
    if (depth)
        glEnable(GL_DEPTH_TEST);
    glPopMatrix();
    glMatrixMode(GL_PROJECTION);
    glPopMatrix();
    glMatrixMode(GL_MODELVIEW);
    return pen - x;
}
