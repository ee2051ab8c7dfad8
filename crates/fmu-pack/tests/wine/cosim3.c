/* The FMI 3.0 twin of cosim.c: the same 2+2 system, Gauss-Seidel at a fixed step, with the
 * FMI 3.0 calls of crates/cft-cosim/src/fmi3.rs in cosim.c's order:
 *
 *   fmi3InstantiateCoSimulation x4; per instance fmi3SetInt32(robot),
 *   fmi3EnterInitializationMode(no tolerance, 0, stop); plants fmi3ExitInitializationMode;
 *   controllers get the plants' q_meas (own, other) and leave initialization; then per step
 *   q_meas -> controllers (q, q_other), controllers' tau -> plants, fmi3DoStep on plant1,
 *   plant2, controller1, controller2.
 *
 * A joint vector is one array variable: one value reference, four values per call.
 *
 * Usage: cosim3 PLANT_LIB PLANT_TOKEN CONTROLLER_LIB CONTROLLER_TOKEN STEPS H PRINT_EVERY
 *               VR_PLANT_ROBOT VR_PLANT_TAU VR_PLANT_Q_MEAS VR_PLANT_Q
 *               VR_CTL_ROBOT VR_CTL_Q VR_CTL_Q_OTHER VR_CTL_TAU [VR=VALUE ...]
 * (FMI 3.0 value references; each trailing VR=VALUE sets all four elements of the Float64
 * array VR of both plants to VALUE before initialization). Prints what cosim.c prints:
 * "t q1[4] q2[4] tau1[4] tau2[4]" every PRINT_EVERY steps with 17 significant digits; exit
 * status 0 on success, 1 on any failed call or a step that asks to terminate.
 */
#include <stdbool.h>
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

typedef void *fmi3Instance;
typedef unsigned int fmi3ValueReference;
typedef int fmi3Status; /* 0 OK, 1 Warning, 2 Discard, 3 Error, 4 Fatal */

typedef void (*LogMessage)(void *, fmi3Status, const char *, const char *);
typedef fmi3Instance (*Instantiate)(const char *, const char *, const char *, bool, bool, bool,
                                    bool, const fmi3ValueReference *, size_t, void *,
                                    LogMessage, void *);
typedef fmi3Status (*Enter)(fmi3Instance, bool, double, double, bool, double);
typedef fmi3Status (*Plain)(fmi3Instance);
typedef fmi3Status (*GetF64)(fmi3Instance, const fmi3ValueReference *, size_t, double *, size_t);
typedef fmi3Status (*SetF64)(fmi3Instance, const fmi3ValueReference *, size_t, const double *,
                             size_t);
typedef fmi3Status (*SetI32)(fmi3Instance, const fmi3ValueReference *, size_t, const int *,
                             size_t);
typedef fmi3Status (*DoStep)(fmi3Instance, double, double, bool, bool *, bool *, bool *,
                             double *);
typedef void (*Free)(fmi3Instance);

typedef struct {
    Instantiate instantiate;
    Enter enter;
    Plain exit, terminate;
    GetF64 get_f64;
    SetF64 set_f64;
    SetI32 set_i32;
    DoStep do_step;
    Free free_instance;
} Api;

static void log_message(void *env, fmi3Status status, const char *category, const char *message) {
    fprintf(stderr, "[%s %d %s] %s\n", env ? (const char *)env : "?", status,
            category ? category : "?", message ? message : "");
}

static void *must(Lib l, const char *name) {
    void *p = lib_symbol(l, name);
    if (!p) {
        fprintf(stderr, "cosim3: %s not found\n", name);
        exit(1);
    }
    return p;
}

static Api load(const char *path) {
    Lib l = open_lib(path);
    if (!l) {
        unsigned long e = lib_error();
        fprintf(stderr, "cosim3: cannot load %s (error %lu)\n", path, e);
        exit(1);
    }
    Api a;
    a.instantiate = (Instantiate)must(l, "fmi3InstantiateCoSimulation");
    a.enter = (Enter)must(l, "fmi3EnterInitializationMode");
    a.exit = (Plain)must(l, "fmi3ExitInitializationMode");
    a.terminate = (Plain)must(l, "fmi3Terminate");
    a.get_f64 = (GetF64)must(l, "fmi3GetFloat64");
    a.set_f64 = (SetF64)must(l, "fmi3SetFloat64");
    a.set_i32 = (SetI32)must(l, "fmi3SetInt32");
    a.do_step = (DoStep)must(l, "fmi3DoStep");
    a.free_instance = (Free)must(l, "fmi3FreeInstance");
    return a;
}

static void check(fmi3Status s, const char *what, const char *who, double t) {
    if (s > 1) {
        fprintf(stderr, "cosim3: %s of %s at t = %.17g returned %d\n", what, who, t, s);
        exit(1);
    }
}

int main(int argc, char **argv) {
    if (argc < 16) {
        fprintf(stderr, "cosim3: at least 15 arguments expected, %d given\n", argc - 1);
        return 2;
    }
    Api plant = load(argv[1]), ctl = load(argv[3]);
    const char *plant_token = argv[2], *ctl_token = argv[4];
    long steps = atol(argv[5]);
    double h = atof(argv[6]);
    long print_every = atol(argv[7]);
    fmi3ValueReference p_robot = (fmi3ValueReference)atol(argv[8]);
    fmi3ValueReference p_tau = (fmi3ValueReference)atol(argv[9]);
    fmi3ValueReference p_q_meas = (fmi3ValueReference)atol(argv[10]);
    fmi3ValueReference p_q = (fmi3ValueReference)atol(argv[11]);
    fmi3ValueReference c_robot = (fmi3ValueReference)atol(argv[12]);
    fmi3ValueReference c_in[2] = {(fmi3ValueReference)atol(argv[13]),
                                  (fmi3ValueReference)atol(argv[14])};
    fmi3ValueReference c_tau = (fmi3ValueReference)atol(argv[15]);

    /* The instance names double as the log callback's environment. */
    static char *names[4] = {"plant1", "plant2", "controller1", "controller2"};
    Api *api[4] = {&plant, &plant, &ctl, &ctl};
    fmi3Instance c[4];
    double stop = (double)steps * h;
    for (int i = 0; i < 4; i++) {
        c[i] = api[i]->instantiate(names[i], i < 2 ? plant_token : ctl_token, NULL, false, false,
                                   false, false, NULL, 0, names[i], log_message, NULL);
        if (!c[i]) {
            fprintf(stderr, "cosim3: fmi3InstantiateCoSimulation of %s failed\n", names[i]);
            return 1;
        }
        int robot = 1 + i % 2;
        check(api[i]->set_i32(c[i], i < 2 ? &p_robot : &c_robot, 1, &robot, 1),
              "fmi3SetInt32(robot)", names[i], 0);
        for (int a = 16; i < 2 && a < argc; a++) {
            fmi3ValueReference vr = (fmi3ValueReference)strtoul(argv[a], NULL, 10);
            const char *eq = strchr(argv[a], '=');
            double value = eq ? atof(eq + 1) : 0.0;
            double values[4] = {value, value, value, value};
            check(plant.set_f64(c[i], &vr, 1, values, 4), "fmi3SetFloat64(parameter)", names[i],
                  0);
        }
        check(api[i]->enter(c[i], false, 0.0, 0.0, true, stop), "fmi3EnterInitializationMode",
              names[i], 0);
    }
    double q[2][4], tau[4], in[8], qtrue[2][4], taus[2][4];
    for (int i = 0; i < 2; i++) {
        check(plant.exit(c[i]), "fmi3ExitInitializationMode", names[i], 0);
        check(plant.get_f64(c[i], &p_q_meas, 1, q[i], 4), "fmi3GetFloat64(q_meas)", names[i], 0);
    }
    for (int i = 0; i < 2; i++) {
        memcpy(in, q[i], sizeof q[i]);
        memcpy(in + 4, q[1 - i], sizeof q[i]);
        check(ctl.set_f64(c[2 + i], c_in, 2, in, 8), "fmi3SetFloat64(q, q_other)", names[2 + i],
              0);
        check(ctl.exit(c[2 + i]), "fmi3ExitInitializationMode", names[2 + i], 0);
    }
    for (long n = 0; n <= steps; n++) {
        double t = (double)n * h;
        for (int i = 0; i < 2; i++)
            check(plant.get_f64(c[i], &p_q_meas, 1, q[i], 4), "fmi3GetFloat64(q_meas)", names[i],
                  t);
        for (int i = 0; i < 2; i++) {
            memcpy(in, q[i], sizeof q[i]);
            memcpy(in + 4, q[1 - i], sizeof q[i]);
            check(ctl.set_f64(c[2 + i], c_in, 2, in, 8), "fmi3SetFloat64(q, q_other)",
                  names[2 + i], t);
        }
        for (int i = 0; i < 2; i++) {
            check(ctl.get_f64(c[2 + i], &c_tau, 1, tau, 4), "fmi3GetFloat64(tau)", names[2 + i],
                  t);
            memcpy(taus[i], tau, sizeof tau);
            check(plant.set_f64(c[i], &p_tau, 1, tau, 4), "fmi3SetFloat64(tau)", names[i], t);
        }
        if (n % print_every == 0 || n == steps) {
            for (int i = 0; i < 2; i++)
                check(plant.get_f64(c[i], &p_q, 1, qtrue[i], 4), "fmi3GetFloat64(q)", names[i], t);
            printf("%.17g", t);
            for (int i = 0; i < 2; i++)
                for (int j = 0; j < 4; j++) printf(" %.17g", qtrue[i][j]);
            for (int i = 0; i < 2; i++)
                for (int j = 0; j < 4; j++) printf(" %.17g", taus[i][j]);
            printf("\n");
        }
        if (n == steps) break;
        for (int i = 0; i < 4; i++) {
            bool event = false, terminate = false, early = false;
            double last = 0.0;
            check(api[i]->do_step(c[i], t, h, true, &event, &terminate, &early, &last),
                  "fmi3DoStep", names[i], t);
            if (terminate || early) {
                fprintf(stderr, "cosim3: fmi3DoStep of %s at t = %.17g: terminate %d, early %d\n",
                        names[i], t, terminate, early);
                return 1;
            }
        }
    }
    for (int i = 0; i < 4; i++) {
        check(api[i]->terminate(c[i]), "fmi3Terminate", names[i], stop);
        api[i]->free_instance(c[i]);
    }
    return 0;
}
