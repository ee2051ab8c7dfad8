/* A minimal FMI 2.0 Co-Simulation master for the 2+2 system (two plants, two controllers,
 * Gauss-Seidel at a fixed step), with the call sequence of crates/cft-cosim/src/run.rs:
 *
 *   fmi2Instantiate x4; per instance fmi2SetInteger(robot), fmi2SetupExperiment(no
 *   tolerance, 0, stop), fmi2EnterInitializationMode; plants fmi2ExitInitializationMode;
 *   controllers get the plants' q_meas (own, other) and leave initialization; then per step
 *   q_meas -> controllers (q, q_other), controllers' tau -> plants, fmi2DoStep on
 *   plant1, plant2, controller1, controller2.
 *
 * Built twice by crates/fmu-pack/tests/wine.rs with zig cc: for Windows (run under wine
 * with the win64 DLLs; each FMU is loaded with LoadLibraryExA(path, NULL,
 * LOAD_WITH_ALTERED_SEARCH_PATH), as Windows masters do, so that DLLs beside it are found)
 * and for Linux (dlopen of the linux64 .so): the same C code drives both.
 *
 * Usage: cosim PLANT_LIB PLANT_GUID CONTROLLER_LIB CONTROLLER_GUID STEPS H PRINT_EVERY
 *              VR_PLANT_ROBOT VR_PLANT_TAU VR_PLANT_Q_MEAS VR_PLANT_Q
 *              VR_CTL_ROBOT VR_CTL_Q VR_CTL_Q_OTHER VR_CTL_TAU [VR=VALUE ...]
 * (each VR_* of an array variable is the value reference of its first element; the four
 * elements are consecutive; each trailing VR=VALUE sets a Real parameter of both plants
 * before initialization). Prints "t q1[4] q2[4] tau1[4] tau2[4]" every PRINT_EVERY steps
 * with 17 significant digits; exit status 0 on success, 1 on any failed call.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _WIN32
#include <windows.h>
typedef HMODULE Lib;
static Lib open_lib(const char *path) {
    return LoadLibraryExA(path, NULL, LOAD_WITH_ALTERED_SEARCH_PATH);
}
static void *lib_symbol(Lib l, const char *name) { return (void *)GetProcAddress(l, name); }
static unsigned long lib_error(void) { return (unsigned long)GetLastError(); }
#else
#include <dlfcn.h>
typedef void *Lib;
static Lib open_lib(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *lib_symbol(Lib l, const char *name) { return dlsym(l, name); }
static unsigned long lib_error(void) {
    fprintf(stderr, "%s\n", dlerror());
    return 0;
}
#endif

typedef void *fmi2Component;
typedef unsigned int fmi2ValueReference;
typedef int fmi2Status; /* 0 OK, 1 Warning, 2 Discard, 3 Error, 4 Fatal, 5 Pending */

typedef struct {
    void (*logger)(void *, const char *, fmi2Status, const char *, const char *, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(void *, fmi2Status);
    void *componentEnvironment;
} fmi2CallbackFunctions;

typedef fmi2Component (*Instantiate)(const char *, int, const char *, const char *,
                                     const fmi2CallbackFunctions *, int, int);
typedef fmi2Status (*Setup)(fmi2Component, int, double, double, int, double);
typedef fmi2Status (*Init)(fmi2Component);
typedef fmi2Status (*Reals)(fmi2Component, const fmi2ValueReference *, size_t, double *);
typedef fmi2Status (*SetReals)(fmi2Component, const fmi2ValueReference *, size_t,
                               const double *);
typedef fmi2Status (*SetInts)(fmi2Component, const fmi2ValueReference *, size_t, const int *);
typedef fmi2Status (*DoStep)(fmi2Component, double, double, int);
typedef void (*Free)(fmi2Component);

typedef struct {
    Instantiate instantiate;
    Setup setup;
    Init enter, exit, terminate;
    Reals get_real;
    SetReals set_real;
    SetInts set_integer;
    DoStep do_step;
    Free free_instance;
} Api;

static void logger(void *env, const char *name, fmi2Status status, const char *category,
                   const char *message, ...) {
    (void)env;
    if (status == 0) return;
    /* The FMUs log with a "%s" format: the one variadic argument is the text. */
    va_list ap;
    va_start(ap, message);
    fprintf(stderr, "[%s %d %s] ", name ? name : "?", status, category ? category : "?");
    vfprintf(stderr, message, ap);
    fputc('\n', stderr);
    va_end(ap);
}

static void *must(Lib l, const char *name) {
    void *p = lib_symbol(l, name);
    if (!p) {
        fprintf(stderr, "cosim: %s not found\n", name);
        exit(1);
    }
    return p;
}

static Api load(const char *path) {
    Lib l = open_lib(path);
    if (!l) {
        unsigned long e = lib_error();
        fprintf(stderr, "cosim: cannot load %s (error %lu)\n", path, e);
        exit(1);
    }
    Api a;
    a.instantiate = (Instantiate)must(l, "fmi2Instantiate");
    a.setup = (Setup)must(l, "fmi2SetupExperiment");
    a.enter = (Init)must(l, "fmi2EnterInitializationMode");
    a.exit = (Init)must(l, "fmi2ExitInitializationMode");
    a.terminate = (Init)must(l, "fmi2Terminate");
    a.get_real = (Reals)must(l, "fmi2GetReal");
    a.set_real = (SetReals)must(l, "fmi2SetReal");
    a.set_integer = (SetInts)must(l, "fmi2SetInteger");
    a.do_step = (DoStep)must(l, "fmi2DoStep");
    a.free_instance = (Free)must(l, "fmi2FreeInstance");
    return a;
}

static void check(fmi2Status s, const char *what, const char *who, double t) {
    if (s > 1) {
        fprintf(stderr, "cosim: %s of %s at t = %.17g returned %d\n", what, who, t, s);
        exit(1);
    }
}

static void vrs4(fmi2ValueReference first, fmi2ValueReference *out) {
    for (int i = 0; i < 4; i++) out[i] = first + (fmi2ValueReference)i;
}

int main(int argc, char **argv) {
    if (argc < 16) {
        fprintf(stderr, "cosim: at least 15 arguments expected, %d given\n", argc - 1);
        return 2;
    }
    Api plant = load(argv[1]), ctl = load(argv[3]);
    const char *plant_guid = argv[2], *ctl_guid = argv[4];
    long steps = atol(argv[5]);
    double h = atof(argv[6]);
    long print_every = atol(argv[7]);
    fmi2ValueReference p_robot = (fmi2ValueReference)atol(argv[8]);
    fmi2ValueReference p_tau[4], p_q_meas[4], p_q[4], c_in[8], c_tau[4];
    vrs4((fmi2ValueReference)atol(argv[9]), p_tau);
    vrs4((fmi2ValueReference)atol(argv[10]), p_q_meas);
    vrs4((fmi2ValueReference)atol(argv[11]), p_q);
    fmi2ValueReference c_robot = (fmi2ValueReference)atol(argv[12]);
    vrs4((fmi2ValueReference)atol(argv[13]), c_in);
    vrs4((fmi2ValueReference)atol(argv[14]), c_in + 4);
    vrs4((fmi2ValueReference)atol(argv[15]), c_tau);

    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    const char *names[4] = {"plant1", "plant2", "controller1", "controller2"};
    Api *api[4] = {&plant, &plant, &ctl, &ctl};
    fmi2Component c[4];
    double stop = (double)steps * h;
    for (int i = 0; i < 4; i++) {
        c[i] = api[i]->instantiate(names[i], 1, i < 2 ? plant_guid : ctl_guid, NULL, &cb, 0, 0);
        if (!c[i]) {
            fprintf(stderr, "cosim: fmi2Instantiate of %s failed\n", names[i]);
            return 1;
        }
        int robot = 1 + i % 2;
        check(api[i]->set_integer(c[i], i < 2 ? &p_robot : &c_robot, 1, &robot),
              "fmi2SetInteger(robot)", names[i], 0);
        for (int a = 16; i < 2 && a < argc; a++) {
            fmi2ValueReference vr = (fmi2ValueReference)strtoul(argv[a], NULL, 10);
            const char *eq = strchr(argv[a], '=');
            double value = eq ? atof(eq + 1) : 0.0;
            check(plant.set_real(c[i], &vr, 1, &value), "fmi2SetReal(parameter)", names[i], 0);
        }
        check(api[i]->setup(c[i], 0, 0.0, 0.0, 1, stop), "fmi2SetupExperiment", names[i], 0);
        check(api[i]->enter(c[i]), "fmi2EnterInitializationMode", names[i], 0);
    }
    double q[2][4], tau[4], in[8], qtrue[2][4], taus[2][4];
    for (int i = 0; i < 2; i++) {
        check(plant.exit(c[i]), "fmi2ExitInitializationMode", names[i], 0);
        check(plant.get_real(c[i], p_q_meas, 4, q[i]), "fmi2GetReal(q_meas)", names[i], 0);
    }
    for (int i = 0; i < 2; i++) {
        memcpy(in, q[i], sizeof q[i]);
        memcpy(in + 4, q[1 - i], sizeof q[i]);
        check(ctl.set_real(c[2 + i], c_in, 8, in), "fmi2SetReal(q, q_other)", names[2 + i], 0);
        check(ctl.exit(c[2 + i]), "fmi2ExitInitializationMode", names[2 + i], 0);
    }
    for (long n = 0; n <= steps; n++) {
        double t = (double)n * h;
        for (int i = 0; i < 2; i++)
            check(plant.get_real(c[i], p_q_meas, 4, q[i]), "fmi2GetReal(q_meas)", names[i], t);
        for (int i = 0; i < 2; i++) {
            memcpy(in, q[i], sizeof q[i]);
            memcpy(in + 4, q[1 - i], sizeof q[i]);
            check(ctl.set_real(c[2 + i], c_in, 8, in), "fmi2SetReal(q, q_other)", names[2 + i], t);
        }
        for (int i = 0; i < 2; i++) {
            check(ctl.get_real(c[2 + i], c_tau, 4, tau), "fmi2GetReal(tau)", names[2 + i], t);
            memcpy(taus[i], tau, sizeof tau);
            check(plant.set_real(c[i], p_tau, 4, tau), "fmi2SetReal(tau)", names[i], t);
        }
        if (n % print_every == 0 || n == steps) {
            for (int i = 0; i < 2; i++)
                check(plant.get_real(c[i], p_q, 4, qtrue[i]), "fmi2GetReal(q)", names[i], t);
            printf("%.17g", t);
            for (int i = 0; i < 2; i++)
                for (int j = 0; j < 4; j++) printf(" %.17g", qtrue[i][j]);
            for (int i = 0; i < 2; i++)
                for (int j = 0; j < 4; j++) printf(" %.17g", taus[i][j]);
            printf("\n");
        }
        if (n == steps) break;
        for (int i = 0; i < 4; i++) check(api[i]->do_step(c[i], t, h, 1), "fmi2DoStep", names[i], t);
    }
    for (int i = 0; i < 4; i++) {
        check(api[i]->terminate(c[i]), "fmi2Terminate", names[i], stop);
        api[i]->free_instance(c[i]);
    }
    return 0;
}
