/* Guideway geometry against hand-derived values: frames, projection, panel chords. */
#include "maglev/guideway.h"
#include "mgtest.h"

static double dot(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

static void straight_frame(void) {
  mg_guideway_def d = mg_guideway_def_default();
  mg_guideway g;
  mg_guideway_init(&g, &d);
  double r[3], t[3], n[3], u[3];
  mg_guideway_frame(&g, 100.0, r, t, n, u);
  CHECK_ABS(r[0], 100.0, 1e-12, "r.x");
  CHECK_ABS(t[0], 1.0, 1e-12, "t.x");
  CHECK_ABS(n[1], 1.0, 1e-12, "n.y");
  CHECK_ABS(u[2], 1.0, 1e-12, "u.z");
}

static void curve_frame_orthonormal(void) {
  for (int left = 0; left <= 1; left++) {
    mg_guideway_def d = mg_guideway_def_default();
    d.radius = 8000.0;
    d.cant = 0.1745;
    d.curve_left = left;
    mg_guideway g;
    mg_guideway_init(&g, &d);
    double r[3], t[3], n[3], u[3];
    mg_guideway_frame(&g, 1234.5, r, t, n, u);
    CHECK_ABS(dot(t, t), 1.0, 1e-12, "|t|");
    CHECK_ABS(dot(n, n), 1.0, 1e-12, "|n|");
    CHECK_ABS(dot(u, u), 1.0, 1e-12, "|u|");
    CHECK_ABS(dot(t, n), 0.0, 1e-12, "t.n");
    CHECK_ABS(dot(t, u), 0.0, 1e-12, "t.u");
    CHECK_ABS(dot(n, u), 0.0, 1e-12, "n.u");
    /* Right-handed: t x n = u. */
    double c[3] = {t[1] * n[2] - t[2] * n[1], t[2] * n[0] - t[0] * n[2], t[0] * n[1] - t[1] * n[0]};
    CHECK_ABS(dot(c, u), 1.0, 1e-12, "t x n = u");
    /* u tilts towards the centre by the cant: the horizontal part of u points to the centre. */
    double centre[3] = {0, left ? 8000.0 : -8000.0, 0};
    double to_c[3] = {centre[0] - r[0], centre[1] - r[1], 0};
    double lc = sqrt(dot(to_c, to_c));
    CHECK_ABS((u[0] * to_c[0] + u[1] * to_c[1]) / lc, sin(0.1745), 1e-12, "cant tilt of u");
    CHECK_ABS(lc, 8000.0, 1e-6, "distance to centre");
  }
}

static void curve_project_roundtrip(void) {
  for (int left = 0; left <= 1; left++) {
    mg_guideway_def d = mg_guideway_def_default();
    d.radius = 8000.0;
    d.cant = 0.1745;
    d.curve_left = left;
    d.lead_in = 50.0;
    mg_guideway g;
    mg_guideway_init(&g, &d);
    const double ss[] = {10.0, 60.0, 777.0, 3000.0};
    for (int k = 0; k < 4; k++) {
      double r[3], t[3], n[3], u[3], p[3];
      mg_guideway_frame(&g, ss[k], r, t, n, u);
      for (int i = 0; i < 3; i++) p[i] = r[i] + 0.37 * n[i] - 0.041 * u[i];
      double s, y, z;
      mg_guideway_project(&g, p, &s, &y, &z);
      CHECK_ABS(s, ss[k], 1e-9, "s");
      CHECK_ABS(y, 0.37, 1e-9, "y");
      CHECK_ABS(z, -0.041, 1e-9, "z");
    }
  }
}

/* A panel on a curve is a chord: its middle sits l^2/(8R) inside the arc. */
static void panel_sagitta(void) {
  mg_guideway_def d = mg_guideway_def_default();
  d.radius = 8000.0;
  mg_guideway g;
  mg_guideway_init(&g, &d);
  double p0[3], t[3], n[3], u[3], len;
  mg_guideway_panel(&g, +1, 3, p0, t, n, u, &len);
  double mid[3];
  for (int i = 0; i < 3; i++) mid[i] = p0[i] + 0.5 * len * t[i];
  double s, y, z;
  mg_guideway_project(&g, mid, &s, &y, &z);
  const double Rw = 8000.0 - d.wall_y; /* the left wall's arc radius */
  const double l = d.panel_length * Rw / 8000.0;
  CHECK_REL(y - d.wall_y, l * l / (8.0 * Rw), 1e-4, "chord sagitta towards the centre");
}

MGT_MAIN(MGT_CASE(straight_frame), MGT_CASE(curve_frame_orthonormal), MGT_CASE(curve_project_roundtrip),
         MGT_CASE(panel_sagitta))
