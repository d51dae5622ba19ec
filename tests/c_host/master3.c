/* A minimal FMI 3.0 co-simulation master in C, as a vehicle toolchain would load an FMU: load the
   binary of this build's platform (x86_64-linux, aarch64-linux or x86_64-windows: gcc, Debian's
   aarch64-linux-gnu-gcc run under qemu-user, MinGW-w64 run under Wine), instantiate, refuse a NaN
   parameter, reset, step a sine road, read outputs.
   Usage: master3 <unzipped FMU dir> <model identifier> <instantiationToken> <vr u> <vr du> <vr R>
          <vr linearized, set to false (-1: none)> <vr output>...
   Prints "bad_R_status <s>" (expects 3 = fmi3Error), "y<i>@<k> <value>" for each output every 100
   steps of 2 ms, and "last <lastSuccessfulTime>" after 1000 steps. */
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _WIN32
#include <windows.h>
#define BINARY "%s\\binaries\\x86_64-windows\\%s.dll"
typedef HMODULE library;
static library load(const char *path) { return LoadLibraryA(path); }
static void *symbol(library h, const char *name) { return (void *)(size_t)GetProcAddress(h, name); }
static const char *load_error(void) { return "LoadLibrary failed"; }
#else
#include <dlfcn.h>
#if defined(__aarch64__)
#define BINARY "%s/binaries/aarch64-linux/%s.so"
#else
#define BINARY "%s/binaries/x86_64-linux/%s.so"
#endif
typedef void *library;
static library load(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *symbol(library h, const char *name) { return dlsym(h, name); }
static const char *load_error(void) { return dlerror(); }
#endif

typedef void (*log_t)(void *, int, const char *, const char *);
typedef void *(*instantiate_t)(const char *, const char *, const char *, bool, bool, bool, bool, const unsigned *,
                               size_t, void *, log_t, void *);
typedef int (*c_t)(void *);
typedef int (*enter_t)(void *, bool, double, double, bool, double);
typedef int (*set_t)(void *, const unsigned *, size_t, const double *, size_t);
typedef int (*setb_t)(void *, const unsigned *, size_t, const bool *, size_t);
typedef int (*get_t)(void *, const unsigned *, size_t, double *, size_t);
typedef int (*dostep_t)(void *, double, double, bool, bool *, bool *, bool *, double *);
typedef void (*free_t)(void *);

static void logger(void *env, int status, const char *category, const char *message) {
    (void)env;
    (void)category;
    fprintf(stderr, "[%d] %s\n", status, message);
}

#define SYM(type, name) type name = (type)symbol(h, "fmi3" #name); if (!name) { printf("missing fmi3" #name "\n"); return 2; }
#define MAX_OUT 32

int main(int argc, char **argv) {
    char lib[4096], resources[4200];
    unsigned vr_in[2], vr_R, vr_out[MAX_OUT];
    int n_out = argc - 8, k, i, status, vr_lin;
    double nan_value = NAN, values[MAX_OUT], last = -1.0;
    bool event, terminate, early;
    (void)nan_value;
    if (argc < 9 || n_out > MAX_OUT) return 2;
    snprintf(lib, sizeof lib, BINARY, argv[1], argv[2]);
    snprintf(resources, sizeof resources, "%s/resources/", argv[1]);
    library h = load(lib);
    if (!h) { printf("load %s: %s\n", lib, load_error()); return 2; }
    SYM(instantiate_t, InstantiateCoSimulation) SYM(enter_t, EnterInitializationMode)
    SYM(c_t, ExitInitializationMode) SYM(c_t, Terminate) SYM(c_t, Reset) SYM(set_t, SetFloat64)
    SYM(get_t, GetFloat64) SYM(setb_t, SetBoolean) SYM(dostep_t, DoStep) SYM(free_t, FreeInstance)
    vr_in[0] = (unsigned)atoi(argv[4]);
    vr_in[1] = (unsigned)atoi(argv[5]);
    vr_R = (unsigned)atoi(argv[6]);
    vr_lin = atoi(argv[7]);
    for (i = 0; i < n_out; i++) vr_out[i] = (unsigned)atoi(argv[8 + i]);
    void *c = InstantiateCoSimulation("master3", argv[3], resources, false, false, false, false, NULL, 0, NULL,
                                      logger, NULL);
    if (!c) { printf("instantiate failed\n"); return 2; }
    printf("bad_R_status %d\n", SetFloat64(c, &vr_R, 1, &nan_value, 1));
    if (Reset(c) != 0) return 3;
    if (vr_lin >= 0) {
        unsigned vr = (unsigned)vr_lin;
        bool no = false;
        if (SetBoolean(c, &vr, 1, &no, 1) != 0) return 3;
    }
    if (EnterInitializationMode(c, false, 0.0, 0.0, true, 2.0) != 0) return 3;
    if (ExitInitializationMode(c) != 0) return 3;
    for (k = 0; k < 1000; k++) {
        double t = k * 0.002, u[2];
        u[0] = 1e-3 * sin(8.8 * t);
        u[1] = (1e-3 * sin(8.8 * (t + 0.002)) - u[0]) / 0.002;
        if (SetFloat64(c, vr_in, 2, u, 2) != 0) return 4;
        status = DoStep(c, t, 0.002, true, &event, &terminate, &early, &last);
        if (status > 1 || event || terminate || early) { printf("step %d: status %d\n", k, status); return 4; }
        if ((k + 1) % 100 == 0) {
            if (GetFloat64(c, vr_out, (size_t)n_out, values, (size_t)n_out) > 1) return 5;
            for (i = 0; i < n_out; i++) printf("y%d@%d %.17g\n", i, k + 1, values[i]);
        }
    }
    printf("last %.17g\n", last);
    Terminate(c);
    FreeInstance(c);
    return 0;
}
