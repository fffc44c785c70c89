/* Ground-coil layout helpers: seeded hash RNG for irregularities and the explicit offsets file. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "em_internal.h"

uint64_t mg_em_splitmix64(uint64_t *state) {
  uint64_t z = (*state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

/* Each key component is folded into the splitmix state in turn, so every (seed, key) pair gives
 * an independent-looking stream position; no state is kept between calls. */
double mg_em_hash_uniform(uint64_t seed, int64_t a, int64_t b, int64_t c, int64_t d) {
  uint64_t st = seed;
  uint64_t h = mg_em_splitmix64(&st);
  const int64_t key[4] = {a, b, c, d};
  for (int i = 0; i < 4; i++) {
    st = h ^ (uint64_t)key[i];
    h = mg_em_splitmix64(&st);
  }
  return (double)(h >> 11) * 0x1.0p-52 - 1.0; /* [-1, 1) */
}

void mg_em_panel_offset(uint64_t seed, const mg_em_def *def, int side, long panel, double *dy,
                        double *dz) {
  if (def->panel_error > 0) {
    *dy = def->panel_error * mg_em_hash_uniform(seed, side, panel, -1, 0);
    *dz = def->panel_error * mg_em_hash_uniform(seed, side, panel, -1, 1);
  } else {
    *dy = *dz = 0;
  }
}

static int cmp_offset(const void *pa, const void *pb) {
  const mg_em_offset *a = pa, *b = pb;
  if (a->side != b->side) return a->side < b->side ? -1 : 1;
  if (a->panel != b->panel) return a->panel < b->panel ? -1 : 1;
  if (a->coil != b->coil) return a->coil < b->coil ? -1 : 1;
  return 0;
}

const mg_em_offset *mg_em_offsets_find(const mg_em_offset *tab, int n, int side, long panel,
                                       int coil) {
  if (!tab || n <= 0) return NULL;
  mg_em_offset key = {side, panel, coil, 0, 0};
  return bsearch(&key, tab, (size_t)n, sizeof *tab, cmp_offset);
}

/* CSV rows "wall,panel,coil,dy_m,dz_m"; a first line that does not start with a wall is a header;
 * '#' starts a comment line. wall is L/R/left/right or +1/-1. */
mg_status mg_em_offsets_load(const char *path, mg_em_offset **out, int *n, mg_diag *diag) {
  *out = NULL;
  *n = 0;
  FILE *f = fopen(path, "r");
  if (!f)
    return mg_diag_set(diag, MG_ERR_INPUT, path, 0, 0, "em.offsets_file: cannot open %s: %s", path,
                       strerror(errno));
  int cap = 0, cnt = 0, line = 0;
  mg_em_offset *tab = NULL;
  char buf[512];
  while (fgets(buf, sizeof buf, f)) {
    line++;
    char *p = buf;
    while (*p == ' ' || *p == '\t') p++;
    if (*p == '#' || *p == '\n' || *p == '\r' || *p == 0) continue;
    char wall[16];
    long panel;
    int coil;
    double dy, dz;
    if (sscanf(p, "%15[^,],%ld,%d,%lf,%lf", wall, &panel, &coil, &dy, &dz) != 5) {
      if (line == 1) continue; /* header */
      free(tab);
      fclose(f);
      return mg_diag_set(diag, MG_ERR_INPUT, path, line, 1,
                         "em.offsets_file: expected wall,panel,coil,dy_m,dz_m");
    }
    int side = 0;
    if (!strcmp(wall, "L") || !strcmp(wall, "left") || !strcmp(wall, "1") || !strcmp(wall, "+1"))
      side = 1;
    else if (!strcmp(wall, "R") || !strcmp(wall, "right") || !strcmp(wall, "-1"))
      side = -1;
    if (!side) {
      if (line == 1) continue;
      free(tab);
      fclose(f);
      return mg_diag_set(diag, MG_ERR_INPUT, path, line, 1,
                         "em.offsets_file: wall must be L or R, got '%s'", wall);
    }
    if (cnt == cap) {
      cap = cap ? 2 * cap : 64;
      mg_em_offset *t = realloc(tab, sizeof *tab * (size_t)cap);
      if (!t) {
        free(tab);
        fclose(f);
        return mg_diag_set(diag, MG_ERR_NOMEM, path, line, 0, "out of memory");
      }
      tab = t;
    }
    tab[cnt++] = (mg_em_offset){side, panel, coil, dy, dz};
  }
  fclose(f);
  if (cnt) qsort(tab, (size_t)cnt, sizeof *tab, cmp_offset);
  *out = tab;
  *n = cnt;
  return MG_OK;
}
