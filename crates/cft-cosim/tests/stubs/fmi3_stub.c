/* A hostile FMI 3.0 Co-Simulation binary for the master's tests (tests/loader.rs): every
 * function the master calls, doing nothing, except what the defines ask for:
 *   DOSTEP_STATUS=n   fmi3DoStep returns n (e.g. 7, outside fmi3Status)
 *   LOG_STATUS=n      fmi3InstantiateCoSimulation logs a message with status n
 *   OMIT_DOSTEP       the binary has no fmi3DoStep */
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include "record.h"

typedef void (*log_t)(void *, int, const char *, const char *);
typedef struct {
  void *environment;
  log_t log;
} instance_t;

#ifndef DOSTEP_STATUS
#define DOSTEP_STATUS 0
#endif

void *fmi3InstantiateCoSimulation(const char *name, const char *token, const char *resources,
                                  bool visible, bool logging_on, bool event_mode,
                                  bool early_return, const uint32_t *required, size_t n_required,
                                  void *environment, log_t log, void *intermediate) {
  instance_t *i = calloc(1, sizeof *i);
  record_instantiation((int)logging_on);
  i->environment = environment;
  i->log = log;
#ifdef LOG_STATUS
  log(environment, LOG_STATUS, "logStatusError", "stub says hello 42");
#endif
  return i;
}
STUB_COMMON_CALLS(fmi3, bool)
int fmi3EnterInitializationMode(void *c, bool td, double tol, double t0, bool sd, double t1) {
  return 0;
}
int fmi3GetFloat64(void *c, const uint32_t *vr, size_t n, double *v, size_t nv) {
  for (size_t k = 0; k < nv; k++) v[k] = 0.0;
  return 0;
}
int fmi3SetFloat64(void *c, const uint32_t *vr, size_t n, const double *v, size_t nv) { return 0; }
int fmi3GetInt32(void *c, const uint32_t *vr, size_t n, int32_t *v, size_t nv) {
  for (size_t k = 0; k < nv; k++) v[k] = 0;
  return 0;
}
int fmi3SetInt32(void *c, const uint32_t *vr, size_t n, const int32_t *v, size_t nv) { return 0; }
int fmi3SetBoolean(void *c, const uint32_t *vr, size_t n, const bool *v, size_t nv) { return 0; }
#ifndef OMIT_DOSTEP
int fmi3DoStep(void *c, double t, double h, bool no_prior, bool *event, bool *terminate,
               bool *early, double *last) {
  *event = false;
  *terminate = false;
  *early = false;
  *last = t + h;
  return DOSTEP_STATUS;
}
#endif
