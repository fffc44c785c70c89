/* Lateral stability of the train on the EDS (levitation: circuits, 500 km/h): after a lateral
 * kick of every bogie, the bogies' sway decays with the yaw dampers and grows without them (the
 * EDS guidance's sway-yaw coupling through the ground coils' L/R feeds the bogie yaw mode at
 * about 5 Hz; measured growth rate +0.9 1/s without yaw dampers, anti-roll bars and with light
 * lateral damping, -1.4 1/s with 1e5 N m s/rad). The cases use light lateral damping (5 % on the
 * lower sway-roll mode): the reference's 15 % alone also damps the mode out. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "maglev/maglev.h"
#include "mgtest.h"
#include "mgtest_world.h"

/* Largest |sway| of any bogie in [0, 0.5 s) and in the last 0.5 s of T seconds after the kick. */
static void kick(double yaw_damping, double lateral_ratio, double T, double *early, double *late) {
  char text[1024];
  snprintf(text, sizeof text,
           "extends: scenes/train/reference.yaml\nsimulation: {settle: 0.5}\ntrain:\n  levitation: circuits\n"
           "  cars:\n    car1: {suspension: {yaw_damping: %g, damping_ratio_lateral: %g}}\n"
           "    car2: {suspension: {yaw_damping: %g, damping_ratio_lateral: %g}}\n"
           "    car3: {suspension: {yaw_damping: %g, damping_ratio_lateral: %g}}\n",
           yaw_damping, lateral_ratio, yaw_damping, lateral_ratio, yaw_damping, lateral_ratio);
  static mg_scene s;
  mg_model *m;
  mg_world *w = mgt_world(text, NULL, 1, &s, &m);
  if (!w) return;
  for (int b = 0; b < m->nbogie; b++) {
    dBodyID body = mg_world_bogie(w, b);
    const dReal *v = dBodyGetLinearVel(body);
    dBodySetLinearVel(body, v[0], v[1] + 0.02, v[2]);
  }
  *early = *late = 0;
  const long n = (long)(T / s.dt);
  for (long i = 0; i < n; i++) {
    if (mg_world_step(w) != MG_OK) {
      /* Only reaching the wall counts as growth; any other failure is a failure of the test. */
      CHECK(strstr(mg_world_error(w), "touches") != NULL, "unexpected failure: %s", mg_world_error(w));
      *late = 1.0;
      break;
    }
    const mg_outputs *o = mg_world_outputs(w);
    for (int b = 0; b < o->nbogie; b++) {
      const double a = fabs(o->bogie_sway[b]);
      if (o->t < 0.5 && a > *early) *early = a;
      if (o->t >= T - 0.5 && a > *late) *late = a;
    }
  }
  mg_world_destroy(w);
  mg_model_destroy(m);
}

static void decays_with_yaw_dampers(void) {
  double e, l;
  kick(1.0e5, 0.05, 3.0, &e, &l);
  printf("  with yaw dampers: max sway %.3g m early, %.3g m late\n", e, l);
  CHECK(e > 1e-4, "the kick moved the bogies (%g m)", e);
  CHECK(l < 0.5 * e, "sway did not decay: %g m late vs %g m early", l, e);
}

static void grows_without_yaw_dampers(void) {
  double e, l;
  kick(0.0, 0.05, 8.0, &e, &l);
  printf("  without yaw dampers: max sway %.3g m early, %.3g m late\n", e, l);
  CHECK(l > 1.5 * e, "expected the known EDS yaw instability: %g m late vs %g m early", l, e);
}

MGT_MAIN(MGT_CASE(decays_with_yaw_dampers), MGT_CASE(grows_without_yaw_dampers))
