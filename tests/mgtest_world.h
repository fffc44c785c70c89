/* Test helper: a settled world from a scene text whose extends: paths resolve against the source
 * tree (MG_SOURCE_DIR). Include after mgtest.h and maglev/maglev.h. */
#ifndef MGTEST_WORLD_H
#define MGTEST_WORLD_H

/* Loads `text` into *s, compiles *m, builds the world with opts (NULL: defaults) and, when
 * `settle` is set, runs the settling phase. Returns the world (the caller destroys it and *m), or
 * NULL after a failed CHECK naming what went wrong. */
static mg_world *mgt_world(const char *text, const mg_world_opts *opts, int settle, mg_scene *s,
                           mg_model **m) {
  const char *src = getenv("MG_SOURCE_DIR");
  mg_diag d = {0};
  *m = NULL;
  if (mg_scene_load_string(text, "test.yaml", src ? src : ".", s, &d) != MG_OK) {
    CHECK(0, "scene: %s (line %d)", d.message, d.line);
    return NULL;
  }
  *m = mg_model_create(s, &d);
  if (!*m) {
    CHECK(0, "model: %s", d.message);
    return NULL;
  }
  mg_world *w = mg_world_create(*m, opts, &d);
  if (!w) {
    CHECK(0, "world: %s", d.message);
    mg_model_destroy(*m);
    *m = NULL;
    return NULL;
  }
  if (settle && mg_world_settle(w) != MG_OK) CHECK(0, "settle: %s", mg_world_error(w));
  return w;
}

#endif
