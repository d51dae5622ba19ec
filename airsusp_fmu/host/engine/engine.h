/* The stepping engine's types: the engine instance, its kept log, and the arguments and results of its
 * measurement units (the ctypes structures of airsusp_fmu.host.engine.runner mirror these). */
#ifndef AIRSUSP_ENGINE_H
#define AIRSUSP_ENGINE_H

#include "fmi2Functions.h"

#define ENG_LOG_MAX 64
#define ENG_MSG_LEN 2048
#define ENG_CAT_LEN 64

typedef struct {
    int status;
    char category[ENG_CAT_LEN];
    char message[ENG_MSG_LEN];
} EngLog;

typedef struct {
    void *lib;
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *free_instance;
    fmi2ResetTYPE *reset;
    fmi2SetupExperimentTYPE *setup_experiment;
    fmi2EnterInitializationModeTYPE *enter_init;
    fmi2ExitInitializationModeTYPE *exit_init;
    fmi2SetRealTYPE *set_real;
    fmi2SetIntegerTYPE *set_integer;
    fmi2SetBooleanTYPE *set_boolean;
    fmi2SetStringTYPE *set_string;
    fmi2GetRealTYPE *get_real;
    fmi2GetBooleanTYPE *get_boolean;
    fmi2DoStepTYPE *do_step;
    fmi2Component component;
    fmi2CallbackFunctions callbacks;
    char *name, *guid, *resources;
    int logging;
    EngLog log[ENG_LOG_MAX];
    long log_first, log_count;
    const char *failed_function;
    int failed_status;
    double failed_time;
    long failed_step;
} Engine;

/* start values by type, set between fmi2EnterInitializationMode and fmi2ExitInitializationMode */
typedef struct {
    size_t n_real;
    const fmi2ValueReference *vr_real;
    const double *real;
    size_t n_integer;
    const fmi2ValueReference *vr_integer;
    const int *integer;
    size_t n_boolean;
    const fmi2ValueReference *vr_boolean;
    const int *boolean;
    size_t n_string;
    const fmi2ValueReference *vr_string;
    const char *const *string;
} EngStart;

/* the two inputs (value, rate) set before each step; the Real and Boolean outputs read after it */
typedef struct {
    fmi2ValueReference vr_in[2];
    size_t n_real;
    const fmi2ValueReference *vr_real;
    size_t n_boolean;
    const fmi2ValueReference *vr_boolean;
} EngIO;

typedef struct {
    double amplitude, tol;
    int min_periods, confirm, max_periods, retries, derivative, extrapolate;
} EngStepped;

/* transient modes the extrapolated settle rule removes (airsusp_fmu.sweeps.phasors.EXTRAPOLATION_MODES) */
#define ENG_MODES 3
#define ENG_ORDER (2 * ENG_MODES + 1)

/* one stepped frequency's result, the fields of airsusp_fmu.sweeps.measure.SteppedPoint */
typedef struct {
    double H_re, H_im, settle, theta;
    int converged, periods, N, status;
} EngPoint;

#endif
