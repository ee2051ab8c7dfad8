/* A hostile FMI 2.0 Co-Simulation binary for the master's tests (tests/loader.rs): every
 * function the master calls, doing nothing, except what the defines ask for:
 *   DOSTEP_STATUS=n   fmi2DoStep returns n (e.g. 7, outside fmi2Status)
 *   DOSTEP_SAYS       fmi2DoStep logs a Discard message first
 *   LOG_STATUS=n      fmi2Instantiate logs a formatted message with status n
 *   OMIT_DOSTEP       the binary has no fmi2DoStep */
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>

#include "record.h"

typedef void (*logger_t)(void *, const char *, int, const char *, const char *, ...);
typedef struct {
  logger_t logger;
  void *(*allocate)(size_t, size_t);
  void (*release)(void *);
  void *step_finished;
  void *environment;
} callbacks_t;
typedef struct {
  callbacks_t cb;
} instance_t;

#ifndef DOSTEP_STATUS
#define DOSTEP_STATUS 0
#endif

void *fmi2Instantiate(const char *name, int type, const char *guid, const char *resources,
                      const callbacks_t *cb, int visible, int logging_on) {
  instance_t *i = calloc(1, sizeof *i);
  record_instantiation((int)logging_on);
  i->cb = *cb;
#ifdef LOG_STATUS
  cb->logger(cb->environment, name, LOG_STATUS, "logStatusError", "stub says %s %d", "hello", 42);
#endif
  return i;
}
STUB_COMMON_CALLS(fmi2, int)
int fmi2SetupExperiment(void *c, int td, double tol, double t0, int sd, double t1) { return 0; }
int fmi2EnterInitializationMode(void *c) { return 0; }
int fmi2GetReal(void *c, const unsigned *vr, size_t n, double *v) {
  for (size_t k = 0; k < n; k++) v[k] = 0.0;
  return 0;
}
int fmi2SetReal(void *c, const unsigned *vr, size_t n, const double *v) { return 0; }
int fmi2GetInteger(void *c, const unsigned *vr, size_t n, int *v) {
  for (size_t k = 0; k < n; k++) v[k] = 0;
  return 0;
}
int fmi2SetInteger(void *c, const unsigned *vr, size_t n, const int *v) { return 0; }
int fmi2SetBoolean(void *c, const unsigned *vr, size_t n, const int *v) { return 0; }
int fmi2SetString(void *c, const unsigned *vr, size_t n, const char *const *v) { return 0; }
#ifndef OMIT_DOSTEP
int fmi2DoStep(void *c, double t, double h, int no_prior) {
#ifdef DOSTEP_SAYS
  instance_t *i = c;
  i->cb.logger(i->cb.environment, "stub", 2, "logStatusDiscard", "the stub refuses t = %g", t);
#endif
  return DOSTEP_STATUS;
}
#endif
