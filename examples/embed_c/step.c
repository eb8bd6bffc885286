/* A C program that embeds hilorl: load the plugins, create an environment, run an episode.
 * Usage: c_host [ENV_ID [CONFIG_JSON]]  (default env.waypoints) */
#include <stdio.h>
#include <stdlib.h>

#include "hilorl/hilorl.h"

int main(int argc, char** argv) {
  const char* id = argc > 1 ? argv[1] : "env.waypoints";
  const char* config = argc > 2 ? argv[2] : "{}";
  hilorl_runtime* rt = hilorl_runtime_create();
  if (!rt) return 2;
  if (hilorl_runtime_load_search_path(rt) != HLR_OK) {
    fprintf(stderr, "c_host: %s\n", hilorl_runtime_last_error(rt));
    hilorl_runtime_destroy(rt);
    return 1;
  }
  printf("hilorl %s, %u components\n", hilorl_version(), hilorl_runtime_component_count(rt));
  hilorl_env* env = hilorl_env_create(rt, id, config);
  if (!env) {
    fprintf(stderr, "c_host: %s\n", hilorl_runtime_last_error(rt));
    hilorl_runtime_destroy(rt);
    return 1;
  }
  const hlr_env_spec* spec = hilorl_env_spec(env);
  double* obs = calloc(spec->observation.dim, sizeof(double));
  double* act = calloc(spec->action.dim, sizeof(double));
  double total = 0.0;
  unsigned steps = 0;
  uint32_t terminated = 0, truncated = 0;
  int rc = 0;
  if (hilorl_env_reset(env, 7, obs) != HLR_OK) rc = 1;
  /* A fixed controller: full speed along the first action axis. */
  for (uint32_t i = 0; i < spec->action.dim; ++i) act[i] = i == 0 ? spec->action.high[i] : 0.0;
  while (rc == 0 && !terminated && !truncated) {
    double reward = 0.0;
    if (hilorl_env_step(env, act, obs, &reward, &terminated, &truncated) != HLR_OK) rc = 1;
    total += reward;
    ++steps;
  }
  if (rc) fprintf(stderr, "c_host: %s\n", hilorl_env_last_error(env));
  else printf("episode: %u steps, return %.4f, obs[0] %.4f\n", steps, total, obs[0]);
  free(obs);
  free(act);
  hilorl_env_destroy(env);
  hilorl_runtime_destroy(rt);
  return rc;
}
