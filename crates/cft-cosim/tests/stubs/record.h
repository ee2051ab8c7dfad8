/* What the stubs of both FMI versions record for the tests: each call appends a line to the
 * file $CFT_STUB_DEBUG_LOGGING names (nothing when it is unset). */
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
