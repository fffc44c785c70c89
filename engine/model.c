/* Compiles a scene into a model: car masses and inertias, static loads, suspension stiffnesses. */
#include "maglev/model.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "maglev/beam.h"
#include "maglev/train.h"

static void box_inertia(double m, const double box[3], double I[3]) {
  I[0] = m * (box[1] * box[1] + box[2] * box[2]) / 12.0;
  I[1] = m * (box[0] * box[0] + box[2] * box[2]) / 12.0;
  I[2] = m * (box[0] * box[0] + box[1] * box[1]) / 12.0;
}

mg_model *mg_model_create(const mg_scene *scene, mg_diag *diag) {
  mg_model *m = calloc(1, sizeof *m);
  if (!m) {
    mg_diag_set(diag, MG_ERR_NOMEM, scene->path, 0, 0, "out of memory");
    return NULL;
  }
  m->scene = *scene;
  m->ncar = scene->ncar;
  m->nbogie = scene->ncar + 1;
  m->measured_car = scene->ncar / 2;
  const double g = scene->gravity;
  const double two_pi = 2.0 * M_PI;

  /* Bogie and car positions along the track: each inner bogie carries the rear end of one car
   * and the front end of the next (articulated). */
  double front = scene->start_s;
  for (int i = 0; i < scene->ncar; i++) {
    const mg_car_def *c = &scene->car[i];
    if (i > 0) front = m->bogie_s[i] + c->front_support;
    m->bogie_s[i] = front - c->front_support;
    m->bogie_s[i + 1] = front - c->rear_support;
    mg_model_car *mc = &m->car[i];
    mc->cg_from_front = 0.5 * c->length;
    mc->s_cg = front - mc->cg_from_front;
  }

  /* Masses and inertias: the elastic model's own (exactly the chain's lumped values) for elastic
   * cars and for rigid cars with mass_from_beam; a box otherwise. */
  for (int i = 0; i < scene->ncar; i++) {
    const mg_car_def *c = &scene->car[i];
    mg_model_car *mc = &m->car[i];
    if (c->elastic || c->mass_from_beam) {
      mg_beam_def bd = c->beam;
      bd.length = c->length;
      if (mg_train_beam_mass_properties(&bd, &mc->mass, mc->inertia, diag) != MG_OK) {
        free(m);
        return NULL;
      }
    } else {
      mc->mass = c->mass;
      box_inertia(c->mass, c->box, mc->inertia);
    }
    /* Load shares of the two ends: the springs of each end are proportional to its static load
     * so the car sinks level and bounce decouples from pitch. */
    const double xf = mc->cg_from_front - c->front_support, xr = mc->cg_from_front - c->rear_support;
    const double share[2] = {-xr / (xf - xr), xf / (xf - xr)};
    const double wb = two_pi * c->suspension.bounce_hz, ws = two_pi * c->suspension.sway_hz;
    for (int e = 0; e < 2; e++) {
      mg_car_end *end = &mc->end[e];
      end->bogie = i + e;
      end->x = e == 0 ? xf : xr;
      end->kz = share[e] * mc->mass * wb * wb;
      end->ky = share[e] * mc->mass * ws * ws;
      end->cz = share[e] * 2.0 * c->suspension.damping_ratio_vertical * mc->mass * wb;
      end->cy = share[e] * 2.0 * c->suspension.damping_ratio_lateral * mc->mass * ws;
      end->kx = c->suspension.link_stiffness;
      end->cx = c->suspension.link_damping;
      end->load = share[e] * mc->mass * g;
      m->bogie_load[i + e] += end->load;
    }
  }
  for (int b = 0; b < m->nbogie; b++) m->bogie_load[b] += scene->bogie.mass * g;
  return m;
}

void mg_model_destroy(mg_model *m) { free(m); }

void mg_model_car_springs(const mg_model *m, int ic, mg_beam_def *def, mg_point_spring sp[4]) {
  const mg_car_def *c = &m->scene.car[ic];
  *def = c->beam;
  def->length = c->length;
  const double dx = def->length / (def->nodes - 1);
  for (int e = 0; e < 2; e++) {
    const mg_car_end *end = &m->car[ic].end[e];
    int node = (int)lround((0.5 * def->length + end->x) / dx);
    if (node < 0) node = 0;
    if (node > def->nodes - 1) node = def->nodes - 1;
    for (int s = 0; s < 2; s++) {
      mg_point_spring *p = &sp[2 * e + s];
      p->node = node;
      p->y = s ? -c->suspension.spring_y : c->suspension.spring_y;
      p->kz = 0.5 * end->kz;
      p->ky = 0.5 * end->ky;
      p->cz = 0.5 * end->cz;
      p->cy = 0.5 * end->cy;
    }
  }
}
