/* What the stubs of both FMI versions share: what they record for the tests (each call
 * appends a line to the file $CFT_STUB_DEBUG_LOGGING names, nothing when it is unset) and
 * the calls both versions declare alike (STUB_COMMON_CALLS). */
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>

/* Instantiation: "loggingOn <on>". */
static void record_instantiation(int logging_on) {
  const char *path = getenv("CFT_STUB_DEBUG_LOGGING");
  FILE *out = path != NULL ? fopen(path, "a") : NULL;
  if (out != NULL) {
    fprintf(out, "loggingOn %d\n", logging_on);
    fclose(out);
  }
}

/* A SetDebugLogging call: "<on> <category> …". */
static void record_debug_logging(int on, size_t n, const char *const *categories) {
  const char *path = getenv("CFT_STUB_DEBUG_LOGGING");
  FILE *out = path != NULL ? fopen(path, "a") : NULL;
  if (out != NULL) {
    fprintf(out, "%d", on);
    for (size_t k = 0; k < n; k++) fprintf(out, " %s", categories[k]);
    fputs("\n", out);
    fclose(out);
  }
}

/* The calls both versions declare alike but for their prefix (fmi2, fmi3) and boolean type:
 * fmiXFreeInstance frees the instance, fmiXSetDebugLogging is recorded, as instantiation is,
 * and fmiXExitInitializationMode and fmiXTerminate do nothing. */
#define STUB_COMMON_CALLS(prefix, boolean)                                                   \
  void prefix##FreeInstance(void *c) { free(c); }                                            \
  int prefix##SetDebugLogging(void *c, boolean on, size_t n, const char *const *categories) { \
    record_debug_logging((int)on, n, categories);                                            \
    return 0;                                                                                \
  }                                                                                          \
  int prefix##ExitInitializationMode(void *c) { return 0; }                                  \
  int prefix##Terminate(void *c) { return 0; }
