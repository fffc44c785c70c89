/* Tabulated side-pair function G(s0, d) of the filament formula: bicubic Hermite interpolation on
 * exact nodal values and derivatives (G, dG/ds0, dG/dd, d2G/ds0dd are all closed form). */
#include <math.h>
#include <stdlib.h>

#include "em_internal.h"

/* Exact G and its derivatives for a = [-la/2, la/2], b = [s0 - lb/2, s0 + lb/2] at distance d. */
static void gexact(double la, double lb, double s0, double d, double out[4]) {
  const double s[4] = {s0 + 0.5 * lb - 0.5 * la, s0 + 0.5 * lb + 0.5 * la, s0 - 0.5 * lb - 0.5 * la,
                       s0 - 0.5 * lb + 0.5 * la};
  const double sg[4] = {1, -1, -1, 1};
  double G = 0, Gs = 0, Gd = 0, Gsd = 0;
  for (int i = 0; i < 4; i++) {
    const double r = sqrt(s[i] * s[i] + d * d);
    const double as = copysign(log((fabs(s[i]) + r) / d), s[i]);
    G += sg[i] * (r - s[i] * as);
    Gs += sg[i] * (-as);
    Gd += sg[i] * (r / d);
    Gsd += sg[i] * (s[i] / (d * r));
  }
  out[0] = G, out[1] = Gs, out[2] = Gd, out[3] = Gsd;
}

int mg_em_gtab_build(mg_em_gtab *t, double la, double lb, double smax, double d0, double d1,
                     double hs, double hd) {
  t->la = la, t->lb = lb, t->hs = hs, t->hd = hd, t->d0 = d0, t->ihs = 1 / hs, t->ihd = 1 / hd;
  t->ns = (int)ceil(smax / hs) + 1;
  t->nd = (int)ceil((d1 - d0) / hd) + 1;
  t->smax = (t->ns - 1) * hs;
  t->d1 = d0 + (t->nd - 1) * hd;
  t->v = malloc(sizeof(double) * 4 * (size_t)t->ns * (size_t)t->nd);
  if (!t->v) return -1;
  /* node (i, j) at s0 = i hs, d = d0 + j hd; stored row by row in s so that the four nodes of a
   * cell are two pairs of neighbours */
  for (int j = 0; j < t->nd; j++)
    for (int i = 0; i < t->ns; i++) gexact(la, lb, i * hs, d0 + j * hd, &t->v[4 * ((size_t)j * t->ns + i)]);
  return 0;
}

void mg_em_gtab_free(mg_em_gtab *t) {
  free(t->v);
  t->v = NULL;
}

/* Bicubic Hermite: value and first derivatives from the four corner nodes' (G, Gs, Gd, Gsd). */
int mg_em_gtab_eval(const mg_em_gtab *t, double s0, double d, double *G, double *Gs, double *Gd) {
  const double sa = fabs(s0);
  if (!(sa < t->smax) || !(d >= t->d0) || !(d < t->d1)) return 0;
  const double x = sa * t->ihs, y = (d - t->d0) * t->ihd;
  const int i = (int)x, j = (int)y;
  const double u = x - i, v = y - j;
  const double u2 = u * u, u3 = u2 * u, v2 = v * v, v3 = v2 * v;
  /* basis in u: value (A0, A1 for the nodes' values; B0, B1 for their slopes) and derivative */
  const double A0 = 2 * u3 - 3 * u2 + 1, A1 = 3 * u2 - 2 * u3, B0 = u3 - 2 * u2 + u, B1 = u3 - u2;
  const double dA0 = 6 * u2 - 6 * u, dA1 = -dA0, dB0 = 3 * u2 - 4 * u + 1, dB1 = 3 * u2 - 2 * u;
  const double C0 = 2 * v3 - 3 * v2 + 1, C1 = 3 * v2 - 2 * v3, D0 = v3 - 2 * v2 + v, D1 = v3 - v2;
  const double dC0 = 6 * v2 - 6 * v, dC1 = -dC0, dD0 = 3 * v2 - 4 * v + 1, dD1 = 3 * v2 - 2 * v;
  const double hs = t->hs, hd = t->hd, ihs = t->ihs, ihd = t->ihd;
  const double *n00 = &t->v[4 * ((size_t)j * t->ns + i)], *n10 = n00 + 4;
  const double *n01 = n00 + 4 * (size_t)t->ns, *n11 = n01 + 4;
  /* per row (d node), combine along s: value g, slope-in-d gd, and their s-derivatives */
  const double g0 = A0 * n00[0] + A1 * n10[0] + hs * (B0 * n00[1] + B1 * n10[1]);
  const double g1 = A0 * n01[0] + A1 * n11[0] + hs * (B0 * n01[1] + B1 * n11[1]);
  const double q0 = A0 * n00[2] + A1 * n10[2] + hs * (B0 * n00[3] + B1 * n10[3]);
  const double q1 = A0 * n01[2] + A1 * n11[2] + hs * (B0 * n01[3] + B1 * n11[3]);
  const double gs0 = (dA0 * n00[0] + dA1 * n10[0]) * ihs + dB0 * n00[1] + dB1 * n10[1];
  const double gs1 = (dA0 * n01[0] + dA1 * n11[0]) * ihs + dB0 * n01[1] + dB1 * n11[1];
  const double qs0 = (dA0 * n00[2] + dA1 * n10[2]) * ihs + dB0 * n00[3] + dB1 * n10[3];
  const double qs1 = (dA0 * n01[2] + dA1 * n11[2]) * ihs + dB0 * n01[3] + dB1 * n11[3];
  *G = C0 * g0 + C1 * g1 + hd * (D0 * q0 + D1 * q1);
  const double gs = C0 * gs0 + C1 * gs1 + hd * (D0 * qs0 + D1 * qs1);
  *Gs = s0 < 0 ? -gs : gs; /* G is even in s0 */
  *Gd = (dC0 * g0 + dC1 * g1) * ihd + dD0 * q0 + dD1 * q1;
  return 1;
}
