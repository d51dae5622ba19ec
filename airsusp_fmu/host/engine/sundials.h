/* The part of the SUNDIALS 7 API the engine's Model Exchange run calls (exchange.c), bound at run time to
 * the libraries fmpy ships (sundials.c): opaque types, the callbacks' types, the functions' table. */
#ifndef AIRSUSP_ENGINE_SUNDIALS_H
#define AIRSUSP_ENGINE_SUNDIALS_H

#include <stddef.h>

typedef void *SUNContext;
typedef void *N_Vector;
typedef void *SUNMatrix;
typedef void *SUNLinearSolver;
typedef int (*CVRhsFn)(double t, N_Vector y, N_Vector ydot, void *user_data);
typedef int (*CVRootFn)(double t, N_Vector y, double *gout, void *user_data);
typedef void (*SUNErrHandlerFn)(int line, const char *func, const char *file, const char *msg, int err_code,
                                void *err_user_data, SUNContext sunctx);

#define CV_BDF 2
#define CV_NORMAL 1
#define CV_ROOT_RETURN 2
#define CV_TSTOP_RETURN 1

typedef struct {
    int loaded;
    int (*version)(int *, int *, int *, char *, int);
    int (*context_create)(int, SUNContext *);
    int (*context_free)(SUNContext *);
    int (*clear_handlers)(SUNContext);
    int (*push_handler)(SUNContext, SUNErrHandlerFn, void *);
    N_Vector (*new_serial)(long long, SUNContext);
    double *(*data)(N_Vector);
    void (*destroy)(N_Vector);
    SUNMatrix (*dense_matrix)(long long, long long, SUNContext);
    void (*matrix_destroy)(SUNMatrix);
    SUNLinearSolver (*dense_solver)(N_Vector, SUNMatrix, SUNContext);
    int (*solver_free)(SUNLinearSolver);
    void *(*create)(int, SUNContext);
    int (*init)(void *, CVRhsFn, double, N_Vector);
    int (*reinit)(void *, double, N_Vector);
    int (*sv_tolerances)(void *, double, N_Vector);
    int (*root_init)(void *, int, CVRootFn);
    int (*set_linear_solver)(void *, SUNLinearSolver, SUNMatrix);
    int (*set_max_step)(void *, double);
    int (*set_max_num_steps)(void *, long);
    int (*set_no_inactive_root_warn)(void *);
    int (*set_user_data)(void *, void *);
    int (*set_stop_time)(void *, double);
    int (*cvode)(void *, double, N_Vector, double *, int);
    int (*root_info)(void *, int *);
    int (*num_steps)(void *, long *);
    int (*num_rhs)(void *, long *);
    void (*free)(void **);
} EngSundials;

/* the table, filled by eng_cvode_load (eng_cv.loaded once it is) */
extern EngSundials eng_cv;

int eng_cvode_load(const char *const *paths, char *err, size_t err_len);

#endif
