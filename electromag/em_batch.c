/* Mutual inductances and gradients of many rectangle pairs at once through the side-pair tables:
 * distances first, then every table lookup in one loop of independent evaluations, then the sums. */
#include <math.h>
#include <string.h>

#include "em_internal.h"

/* Closed-form side pair (as mg_em_rect_mutual's): G for a = [-la/2, la/2], b = s0 + [-lb/2, lb/2]
 * at distance d, with dG/ds0 and dG/dd. */
static double gpair_exact(double la, double lb, double s0, double d, double *gs, double *gd) {
  double G = 0, S = 0, D = 0;
  const double e[4] = {s0 + 0.5 * lb - 0.5 * la, s0 + 0.5 * lb + 0.5 * la, s0 - 0.5 * lb - 0.5 * la,
                       s0 - 0.5 * lb + 0.5 * la};
  const double sg[4] = {1, -1, -1, 1};
  for (int i = 0; i < 4; i++) {
    const double r = sqrt(e[i] * e[i] + d * d);
    const double as = copysign(log((fabs(e[i]) + r) / d), e[i]);
    G += sg[i] * (r - e[i] * as);
    S += sg[i] * (-as);
    D += sg[i] * (r / d);
  }
  *gs = S;
  *gd = D;
  return G;
}

/* Looks up q queries (|s0| per group of 4 in sa[q/4], distance d[q]) in t, the closed form for
 * any query outside it (or for all if t has no values): G, dG/d|s0|, dG/dd. */
static inline __attribute__((always_inline)) void lookup(const mg_em_gtab *t, double la, double lb, int q, const double *sa,
                   const double *d, double *G, double *Gs, double *Gd) {
  if (t && t->v) {
    for (int i = 0; i < q; i++)
      if (!mg_em_gtab_eval_abs(t, sa[i >> 2], d[i], &G[i], &Gs[i], &Gd[i]))
        G[i] = gpair_exact(la, lb, sa[i >> 2], d[i], &Gs[i], &Gd[i]);
  } else {
    for (int i = 0; i < q; i++) G[i] = gpair_exact(la, lb, sa[i >> 2], d[i], &Gs[i], &Gd[i]);
  }
}

/* On x86-64 with GCC, the batch is compiled twice, for the baseline and for x86-64-v3 (AVX2),
 * chosen once at load time by the CPU. Both clones round identically: ISO C mode keeps
 * floating-point contraction off (no FMA), and the vector lanes do the same operations. */
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(__SANITIZE_ADDRESS__)
#define EM_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define EM_CLONES
#endif

size_t mg_em_rect_batch_work(int n) { return (size_t)22 * (size_t)n; }

EM_CLONES void mg_em_rect_batch(const mg_em_gtab *tx, const mg_em_gtab *tz, double la, double ha, double lb,
                      double hb, int n, const double *r, double *M, double *grad, double *work) {
  /* work: |rx| [n], |rz| [n], x-side distances [4n], z-side distances [4n], G, Gs, Gd [4n] each
   * (x sides, then reused for the z sides after the x sums) */
  double *sx = work, *sz = sx + n, *dx4 = sz + n, *dz4 = dx4 + 4 * (size_t)n;
  double *G = dz4 + 4 * (size_t)n, *Gs = G + 4 * (size_t)n, *Gd = Gs + 4 * (size_t)n;
  /* the four side pairs c = (pb, pa) in (-1,-1), (-1,1), (1,-1), (1,1) (mg_em_rect_mutual's order):
   * sides along x are offset in z by ez[c], sides along z in x by ex[c]; sign pa pb */
  const mg_v4d ez = {-0.5 * hb + 0.5 * ha, -0.5 * hb - 0.5 * ha, 0.5 * hb + 0.5 * ha, 0.5 * hb - 0.5 * ha};
  const mg_v4d ex = {-0.5 * lb + 0.5 * la, -0.5 * lb - 0.5 * la, 0.5 * lb + 0.5 * la, 0.5 * lb - 0.5 * la};
  const mg_v4d sg = {1, -1, -1, 1};
  for (int i = 0; i < n; i++) {
    const double rx = r[3 * i], ry = r[3 * i + 1], rz = r[3 * i + 2];
    sx[i] = fabs(rx);
    sz[i] = fabs(rz);
    const mg_v4d dz = rz + ez, dx = rx + ex;
    const mg_v4d qx = ry * ry + dz * dz, qz = ry * ry + dx * dx;
    for (int c = 0; c < 4; c++) dx4[4 * i + c] = sqrt(qx[c]), dz4[4 * i + c] = sqrt(qz[c]);
  }
  lookup(tx, la, lb, 4 * n, sx, dx4, G, Gs, Gd);
  for (int i = 0; i < n; i++) {
    const double rx = r[3 * i], ry = r[3 * i + 1], rz = r[3 * i + 2];
    const double sgx = rx < 0 ? -1.0 : 1.0;
    mg_v4d g, gs, gd, dd;
    memcpy(&g, &G[4 * i], sizeof g);
    memcpy(&gs, &Gs[4 * i], sizeof gs);
    memcpy(&gd, &Gd[4 * i], sizeof gd);
    memcpy(&dd, &dx4[4 * i], sizeof dd);
    const mg_v4d m = sg * g, mx = sg * gs, k = sg * gd / dd, mz = k * (rz + ez);
    if (M) M[i] = m[0] + m[1] + m[2] + m[3];
    grad[3 * i] = sgx * (mx[0] + mx[1] + mx[2] + mx[3]);
    grad[3 * i + 1] = ry * (k[0] + k[1] + k[2] + k[3]);
    grad[3 * i + 2] = mz[0] + mz[1] + mz[2] + mz[3];
  }
  lookup(tz, ha, hb, 4 * n, sz, dz4, G, Gs, Gd);
  for (int i = 0; i < n; i++) {
    const double rx = r[3 * i], ry = r[3 * i + 1], rz = r[3 * i + 2];
    const double sgz = rz < 0 ? -1.0 : 1.0;
    mg_v4d g, gs, gd, dd;
    memcpy(&g, &G[4 * i], sizeof g);
    memcpy(&gs, &Gs[4 * i], sizeof gs);
    memcpy(&gd, &Gd[4 * i], sizeof gd);
    memcpy(&dd, &dz4[4 * i], sizeof dd);
    const mg_v4d m = sg * g, mz = sg * gs, k = sg * gd / dd, mx = k * (rx + ex);
    if (M) M[i] = MG_MU0_4PI * (M[i] + (m[0] + m[1] + m[2] + m[3]));
    grad[3 * i] = MG_MU0_4PI * (grad[3 * i] + (mx[0] + mx[1] + mx[2] + mx[3]));
    grad[3 * i + 1] = MG_MU0_4PI * (grad[3 * i + 1] + ry * (k[0] + k[1] + k[2] + k[3]));
    grad[3 * i + 2] = MG_MU0_4PI * (grad[3 * i + 2] + sgz * (mz[0] + mz[1] + mz[2] + mz[3]));
  }
}
