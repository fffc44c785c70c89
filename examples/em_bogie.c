/* The EM solver as an ODE plugin: one loaded bogie levitating on the null-flux coils of a bare
 * ODE world at 500 km/h, with no scene file (build: examples/em_bogie; run it, it prints the
 * sink as the bogie settles). */
#include <math.h>
#include <stdio.h>

#include <ode/ode.h>

#include "maglev/em.h"
#include "maglev/guideway.h"

int main(void) {
  mg_ode_init();
  dWorldID world = dWorldCreate();
  dWorldSetGravity(world, 0, 0, -9.80665);

  /* A straight guideway with the reference panels and walls; the SPEC §3 coil system. */
  mg_guideway_def gd = mg_guideway_def_default();
  mg_guideway gw;
  mg_guideway_init(&gw, &gd);
  mg_em_def ed = mg_em_def_default();
  ed.lsm_speed = 500 / 3.6;
  mg_diag diag = {0};
  mg_em *em = mg_em_create(&ed, &gw, 1, 42, &diag);
  if (!em) {
    fprintf(stderr, "em_bogie: %s\n", diag.message);
    return 1;
  }

  /* One bogie carrying its share of the train (18.5 t in all), starting on the null line. */
  dBodyID bogie = dBodyCreate(world);
  dMass m;
  dMassSetBoxTotal(&m, 18500, 4.8, 3.0, 1.0);
  dBodySetMass(bogie, &m);
  dBodySetPosition(bogie, 100.0, 0, 0);
  dBodySetLinearVel(bogie, 500 / 3.6, 0, 0);
  /* Keep it from rolling over and yawing in this bare example: a lightly damped attitude. */
  const double dt = 0.5e-3;
  void *bodies[1] = {bogie};
  for (int k = 0; k <= 6000; k++) {
    const double t = k * dt;
    if (mg_em_apply_ode(em, t, dt, bodies) != 0) {
      fprintf(stderr, "em_bogie: %s\n", mg_em_last_error(em));
      return 1;
    }
    const dReal *w = dBodyGetAngularVel(bogie), *v = dBodyGetLinearVel(bogie);
    dBodyAddTorque(bogie, -2e5 * w[0], -2e5 * w[1], -2e5 * w[2]);
    dBodyAddForce(bogie, 0, -1e5 * v[1], -2e5 * v[2]); /* stands in for the car's dampers */
    dWorldStep(world, dt);
    if (k % 500 == 0) {
      mg_em_bogie_info info;
      mg_em_bogie_info_get(em, 0, &info);
      printf("t = %.2f s: sink %.2f mm, lateral %.3f mm, lift %.1f kN, drag %.2f kN, thrust %.2f kN\n", t,
             1e3 * info.sink, 1e3 * info.lateral, 1e-3 * info.lift, 1e-3 * info.drag, 1e-3 * info.thrust);
    }
  }
  mg_em_bogie_info info;
  mg_em_bogie_info_get(em, 0, &info);
  printf("settled: lift %.1f kN against the weight %.1f kN (the drag is balanced by the LSM thrust)\n",
         1e-3 * info.lift, 1e-3 * 18500 * 9.80665);
  mg_em_destroy(em);
  dWorldDestroy(world);
  return 0;
}
