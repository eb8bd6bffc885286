/* Train, evaluate and synthesise through the embedding API, with a progress callback.
 * Usage: c_train OUT_DIR [CONFIG_JSON]   (env.waypoints with its embedded preset) */
#include <stdio.h>

#include "hilorl/hilorl.h"

static void on_progress(void* user, const char* stage, uint32_t epoch, uint32_t epochs, uint64_t env_steps,
                        double success) {
  unsigned* calls = (unsigned*)user;
  ++*calls;
  printf("progress: %s %u/%u, %llu steps, success %.3f\n", stage, (unsigned)epoch, (unsigned)epochs,
         (unsigned long long)env_steps, success);
}

int main(int argc, char** argv) {
  if (argc < 2) {
    fprintf(stderr, "usage: c_train OUT_DIR [CONFIG_JSON]\n");
    return 2;
  }
  hilorl_runtime* rt = hilorl_runtime_create();
  if (!rt || hilorl_runtime_load_search_path(rt) != HLR_OK) {
    fprintf(stderr, "c_train: %s\n", rt ? hilorl_runtime_last_error(rt) : "out of memory");
    return 1;
  }
  hilorl_trainer* t = hilorl_trainer_create(rt, "env.waypoints", argc > 2 ? argv[2] : NULL, argv[1], 0);
  if (!t) {
    fprintf(stderr, "c_train: %s\n", hilorl_runtime_last_error(rt));
    hilorl_runtime_destroy(rt);
    return 1;
  }
  unsigned calls = 0;
  int rc = 0;
  hilorl_trainer_set_progress(t, on_progress, &calls);
  if (hilorl_trainer_run(t) != HLR_OK) rc = 1;
  if (!rc) printf("evaluation: %s\n", hilorl_trainer_result_json(t));
  if (!rc && hilorl_trainer_synthesise(t, 200, 20, NULL) != HLR_OK) rc = 1;
  if (!rc) printf("automaton: %s\n", hilorl_trainer_result_json(t));
  if (rc) fprintf(stderr, "c_train: %s\n", hilorl_trainer_last_error(t));
  printf("progress callbacks: %u\n", calls);
  hilorl_trainer_destroy(t);
  hilorl_runtime_destroy(rt);
  return rc;
}
