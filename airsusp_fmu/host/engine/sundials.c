/* Binding the engine to the SUNDIALS 7 libraries fmpy ships (core, nvecserial, sunmatrixdense, sunlinsoldense,
 * cvode), loaded with dlopen from the paths the caller gives (airsusp_fmu.host.engine.model_exchange). */
#include <dlfcn.h>
#include <stdio.h>

#include "sundials.h"

EngSundials eng_cv;


static void *cv_symbol(void *lib, const char *name, int *missing) {
    void *f = lib ? dlsym(lib, name) : NULL;
    if (f == NULL)
        *missing = 1;
    return f;
}

/* Load fmpy's SUNDIALS libraries (core, nvecserial, sunmatrixdense, sunlinsoldense, cvode: in this order,
 * each resolves the ones before); 0, or -1 with the reason in err. Once per process. */
int eng_cvode_load(const char *const *paths, char *err, size_t err_len) {
    void *lib[5];
    int i, missing = 0, major = 0, minor = 0, patch = 0;
    char label[16] = "";
    if (eng_cv.loaded)
        return 0;
    for (i = 0; i < 5; i++) {
        lib[i] = dlopen(paths[i], RTLD_NOW | RTLD_GLOBAL);
        if (lib[i] == NULL) {
            snprintf(err, err_len, "dlopen of fmpy's SUNDIALS library failed: %s", dlerror());
            return -1;
        }
    }
    *(void **)&eng_cv.version = cv_symbol(lib[0], "SUNDIALSGetVersionNumber", &missing);
    *(void **)&eng_cv.context_create = cv_symbol(lib[0], "SUNContext_Create", &missing);
    *(void **)&eng_cv.context_free = cv_symbol(lib[0], "SUNContext_Free", &missing);
    *(void **)&eng_cv.clear_handlers = cv_symbol(lib[0], "SUNContext_ClearErrHandlers", &missing);
    *(void **)&eng_cv.push_handler = cv_symbol(lib[0], "SUNContext_PushErrHandler", &missing);
    *(void **)&eng_cv.data = cv_symbol(lib[0], "N_VGetArrayPointer", &missing);
    *(void **)&eng_cv.destroy = cv_symbol(lib[0], "N_VDestroy", &missing);
    *(void **)&eng_cv.matrix_destroy = cv_symbol(lib[0], "SUNMatDestroy", &missing);
    *(void **)&eng_cv.solver_free = cv_symbol(lib[0], "SUNLinSolFree", &missing);
    *(void **)&eng_cv.new_serial = cv_symbol(lib[1], "N_VNew_Serial", &missing);
    *(void **)&eng_cv.dense_matrix = cv_symbol(lib[2], "SUNDenseMatrix", &missing);
    *(void **)&eng_cv.dense_solver = cv_symbol(lib[3], "SUNLinSol_Dense", &missing);
    *(void **)&eng_cv.create = cv_symbol(lib[4], "CVodeCreate", &missing);
    *(void **)&eng_cv.init = cv_symbol(lib[4], "CVodeInit", &missing);
    *(void **)&eng_cv.reinit = cv_symbol(lib[4], "CVodeReInit", &missing);
    *(void **)&eng_cv.sv_tolerances = cv_symbol(lib[4], "CVodeSVtolerances", &missing);
    *(void **)&eng_cv.root_init = cv_symbol(lib[4], "CVodeRootInit", &missing);
    *(void **)&eng_cv.set_linear_solver = cv_symbol(lib[4], "CVodeSetLinearSolver", &missing);
    *(void **)&eng_cv.set_max_step = cv_symbol(lib[4], "CVodeSetMaxStep", &missing);
    *(void **)&eng_cv.set_max_num_steps = cv_symbol(lib[4], "CVodeSetMaxNumSteps", &missing);
    *(void **)&eng_cv.set_no_inactive_root_warn = cv_symbol(lib[4], "CVodeSetNoInactiveRootWarn", &missing);
    *(void **)&eng_cv.set_user_data = cv_symbol(lib[4], "CVodeSetUserData", &missing);
    *(void **)&eng_cv.set_stop_time = cv_symbol(lib[4], "CVodeSetStopTime", &missing);
    *(void **)&eng_cv.cvode = cv_symbol(lib[4], "CVode", &missing);
    *(void **)&eng_cv.root_info = cv_symbol(lib[4], "CVodeGetRootInfo", &missing);
    *(void **)&eng_cv.num_steps = cv_symbol(lib[4], "CVodeGetNumSteps", &missing);
    *(void **)&eng_cv.num_rhs = cv_symbol(lib[4], "CVodeGetNumRhsEvals", &missing);
    *(void **)&eng_cv.free = cv_symbol(lib[4], "CVodeFree", &missing);
    if (missing) {
        snprintf(err, err_len, "fmpy's SUNDIALS libraries lack a function of the SUNDIALS 7 API the engine calls");
        return -1;
    }
    eng_cv.version(&major, &minor, &patch, label, (int)sizeof label);
    if (major != 7) {
        snprintf(err, err_len, "fmpy's SUNDIALS is version %d.%d.%d; the engine is written for SUNDIALS 7", major,
                 minor, patch);
        return -1;
    }
    eng_cv.loaded = 1;
    return 0;
}

