/* A minimal FMI 2.0 co-simulation master in C, as a vehicle toolchain would load an FMU:
   dlopen the binary, instantiate, set start values, step a sine road, read outputs.
   Usage: master <unzipped FMU dir> <model identifier> <guid> <vr u> <vr du> <vr z> <vr R>
   Prints "bad_R_status <s>" for a NaN resistance (expects 3 = fmi2Error), then "z <value>" after 2 s. */
#include <dlfcn.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef void *(*instantiate_t)(const char *, int, const char *, const char *, const void *, int, int);
typedef int (*c_t)(void *);
typedef int (*setup_t)(void *, int, double, double, int, double);
typedef int (*setreal_t)(void *, const unsigned *, size_t, const double *);
typedef int (*getreal_t)(void *, const unsigned *, size_t, double *);
typedef int (*dostep_t)(void *, double, double, int);
typedef void (*free_t)(void *);

static void logger(void *env, const char *inst, int status, const char *cat, const char *msg, ...) {
    va_list ap;
    va_start(ap, msg);
    fprintf(stderr, "[%d] ", status);
    vfprintf(stderr, msg, ap);
    fprintf(stderr, "\n");
    va_end(ap);
}

struct callbacks { void *logger, *alloc, *free, *step_finished, *env; };

#define SYM(type, name) type name = (type)dlsym(h, "fmi2" #name); if (!name) { printf("missing fmi2" #name "\n"); return 2; }

int main(int argc, char **argv) {
    if (argc != 8) return 2;
    char lib[4096], uri[4200];
    snprintf(lib, sizeof lib, "%s/binaries/linux64/%s.so", argv[1], argv[2]);
    snprintf(uri, sizeof uri, "file://%s/resources", argv[1]);
    void *h = dlopen(lib, RTLD_NOW | RTLD_LOCAL);
    if (!h) { printf("dlopen: %s\n", dlerror()); return 2; }
    SYM(instantiate_t, Instantiate) SYM(setup_t, SetupExperiment) SYM(c_t, EnterInitializationMode)
    SYM(c_t, ExitInitializationMode) SYM(c_t, Reset) SYM(setreal_t, SetReal) SYM(getreal_t, GetReal)
    SYM(dostep_t, DoStep) SYM(c_t, Terminate) SYM(free_t, FreeInstance)
    struct callbacks cb = { (void *)logger, (void *)calloc, (void *)free, NULL, NULL };
    void *c = Instantiate("c-host", 1, argv[3], uri, &cb, 0, 0);
    if (!c) { printf("instantiate failed\n"); return 2; }
    unsigned vu = atoi(argv[4]), vdu = atoi(argv[5]), vz = atoi(argv[6]), vR = atoi(argv[7]);
    SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0);
    EnterInitializationMode(c);
    double bad = NAN;
    printf("bad_R_status %d\n", SetReal(c, &vR, 1, &bad));
    Reset(c);
    SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0);
    EnterInitializationMode(c);
    ExitInitializationMode(c);
    const double w = 8.8, U = 1e-3, hs = 0.002;
    for (int k = 0; k < 1000; k++) {
        double t = k * hs, u0 = U * sin(w * t), u1 = U * sin(w * (t + hs)), in[2] = { u0, (u1 - u0) / hs };
        unsigned vrs[2] = { vu, vdu };
        SetReal(c, vrs, 2, in);
        if (DoStep(c, t, hs, 1) != 0) { printf("step failed at %d\n", k); return 1; }
    }
    double z;
    GetReal(c, &vz, 1, &z);
    printf("z %.17g\n", z);
    Terminate(c);
    FreeInstance(c);
    return 0;
}
