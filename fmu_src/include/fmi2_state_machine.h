/*
 * The FMI 2.0 state machine of co-simulation and Model Exchange, as one table shared by every
 * airsusp FMU binary (an instance lives in the states of the interface it was instantiated for:
 * the step states for co-simulation, event and continuous-time mode for Model Exchange).
 *
 * The states of the standard's calling-sequence diagrams are bits; for each FMI
 * function FMI2SM_ALLOWED_<function> is the set of states in which the standard allows the call. A
 * call outside its set is refused with fmi2Error and a message naming the function and the state;
 * like every fmi2Error it leaves the instance in state error (FMI 2.0, 2.1.3: then only a restored
 * state or fmi2Reset goes on). fmi2sm_after gives the state a call leaves the instance in, from the
 * state it was called in and the status it returned.
 *
 * C99, no FMI types: statuses are the fmi2Status values as plain ints (0 OK, 1 Warning, 2 Discard,
 * 3 Error, 4 Fatal, 5 Pending), so model code can include this without the FMI headers.
 */
#ifndef AIRSUSP_FMI2_STATE_MACHINE_H
#define AIRSUSP_FMI2_STATE_MACHINE_H

#include <stddef.h>
#include <stdio.h>
#include <string.h>

enum {
    FMI2SM_START_END = 1 << 0,           /* before fmi2Instantiate, after fmi2FreeInstance */
    FMI2SM_INSTANTIATED = 1 << 1,        /* after fmi2Instantiate or fmi2Reset */
    FMI2SM_INITIALIZATION_MODE = 1 << 2, /* after fmi2EnterInitializationMode */
    FMI2SM_STEP_COMPLETE = 1 << 3,       /* after fmi2ExitInitializationMode or a completed fmi2DoStep */
    FMI2SM_STEP_IN_PROGRESS = 1 << 4,    /* an asynchronous fmi2DoStep returned fmi2Pending */
    FMI2SM_STEP_FAILED = 1 << 5,         /* fmi2DoStep returned fmi2Discard */
    FMI2SM_STEP_CANCELED = 1 << 6,       /* fmi2CancelStep */
    FMI2SM_TERMINATED = 1 << 7,          /* after fmi2Terminate */
    FMI2SM_ERROR = 1 << 8,               /* a call returned fmi2Error */
    FMI2SM_FATAL = 1 << 9,               /* a call returned fmi2Fatal */
    FMI2SM_EVENT_MODE = 1 << 10,         /* Model Exchange: after fmi2ExitInitializationMode, fmi2EnterEventMode */
    FMI2SM_CONTINUOUS_TIME_MODE = 1 << 11 /* Model Exchange: after fmi2EnterContinuousTimeMode */
};
#define FMI2SM_LAST_STATE FMI2SM_CONTINUOUS_TIME_MODE
/* the Model Exchange states in which the model's equations are evaluated */
#define FMI2SM_ME_RUNNING (FMI2SM_EVENT_MODE | FMI2SM_CONTINUOUS_TIME_MODE)

#define FMI2SM_ANY_LIVE                                                                            \
    (FMI2SM_INSTANTIATED | FMI2SM_INITIALIZATION_MODE | FMI2SM_STEP_COMPLETE |                     \
     FMI2SM_STEP_IN_PROGRESS | FMI2SM_STEP_FAILED | FMI2SM_STEP_CANCELED | FMI2SM_TERMINATED |     \
     FMI2SM_ERROR | FMI2SM_ME_RUNNING)
/* every live state but a step in progress (its result is still to come) */
#define FMI2SM_SETTLED (FMI2SM_ANY_LIVE & ~FMI2SM_STEP_IN_PROGRESS)

#define FMI2SM_ALLOWED_GetTypesPlatform (FMI2SM_START_END | FMI2SM_ANY_LIVE)
#define FMI2SM_ALLOWED_GetVersion (FMI2SM_START_END | FMI2SM_ANY_LIVE)
#define FMI2SM_ALLOWED_SetDebugLogging FMI2SM_ANY_LIVE
#define FMI2SM_ALLOWED_Instantiate FMI2SM_START_END
#define FMI2SM_ALLOWED_FreeInstance FMI2SM_SETTLED
#define FMI2SM_ALLOWED_SetupExperiment FMI2SM_INSTANTIATED
#define FMI2SM_ALLOWED_EnterInitializationMode FMI2SM_INSTANTIATED
#define FMI2SM_ALLOWED_ExitInitializationMode FMI2SM_INITIALIZATION_MODE
#define FMI2SM_ALLOWED_Terminate (FMI2SM_STEP_COMPLETE | FMI2SM_STEP_FAILED | FMI2SM_ME_RUNNING)
#define FMI2SM_ALLOWED_Reset FMI2SM_SETTLED
#define FMI2SM_ALLOWED_GetReal                                                                     \
    (FMI2SM_INITIALIZATION_MODE | FMI2SM_STEP_COMPLETE | FMI2SM_STEP_FAILED |                      \
     FMI2SM_STEP_CANCELED | FMI2SM_TERMINATED | FMI2SM_ERROR | FMI2SM_ME_RUNNING)
#define FMI2SM_ALLOWED_GetInteger FMI2SM_ALLOWED_GetReal
#define FMI2SM_ALLOWED_GetBoolean FMI2SM_ALLOWED_GetReal
#define FMI2SM_ALLOWED_GetString FMI2SM_ALLOWED_GetReal
/* Model Exchange: Real inputs in either mode, the other types (parameters here) in event mode only */
#define FMI2SM_ALLOWED_SetReal                                                                     \
    (FMI2SM_INSTANTIATED | FMI2SM_INITIALIZATION_MODE | FMI2SM_STEP_COMPLETE | FMI2SM_ME_RUNNING)
#define FMI2SM_ALLOWED_SetInteger                                                                  \
    (FMI2SM_INSTANTIATED | FMI2SM_INITIALIZATION_MODE | FMI2SM_STEP_COMPLETE | FMI2SM_EVENT_MODE)
#define FMI2SM_ALLOWED_SetBoolean FMI2SM_ALLOWED_SetInteger
#define FMI2SM_ALLOWED_SetString FMI2SM_ALLOWED_SetInteger
#define FMI2SM_ALLOWED_GetFMUstate FMI2SM_SETTLED
#define FMI2SM_ALLOWED_SetFMUstate FMI2SM_SETTLED
#define FMI2SM_ALLOWED_FreeFMUstate FMI2SM_SETTLED
#define FMI2SM_ALLOWED_SerializedFMUstateSize FMI2SM_SETTLED
#define FMI2SM_ALLOWED_SerializeFMUstate FMI2SM_SETTLED
#define FMI2SM_ALLOWED_DeSerializeFMUstate FMI2SM_SETTLED
#define FMI2SM_ALLOWED_GetDirectionalDerivative FMI2SM_ALLOWED_GetReal
#define FMI2SM_ALLOWED_SetRealInputDerivatives                                                    \
    (FMI2SM_INSTANTIATED | FMI2SM_INITIALIZATION_MODE | FMI2SM_STEP_COMPLETE)
#define FMI2SM_ALLOWED_GetRealOutputDerivatives                                                   \
    (FMI2SM_STEP_COMPLETE | FMI2SM_STEP_FAILED | FMI2SM_STEP_CANCELED | FMI2SM_TERMINATED |        \
     FMI2SM_ERROR)
#define FMI2SM_ALLOWED_DoStep FMI2SM_STEP_COMPLETE
#define FMI2SM_ALLOWED_CancelStep FMI2SM_STEP_IN_PROGRESS
#define FMI2SM_ALLOWED_GetStatus                                                                   \
    (FMI2SM_STEP_COMPLETE | FMI2SM_STEP_IN_PROGRESS | FMI2SM_STEP_FAILED | FMI2SM_TERMINATED)
#define FMI2SM_ALLOWED_GetRealStatus FMI2SM_ALLOWED_GetStatus
#define FMI2SM_ALLOWED_GetIntegerStatus FMI2SM_ALLOWED_GetStatus
#define FMI2SM_ALLOWED_GetBooleanStatus FMI2SM_ALLOWED_GetStatus
#define FMI2SM_ALLOWED_GetStringStatus FMI2SM_ALLOWED_GetStatus
/* Model Exchange only */
#define FMI2SM_ALLOWED_EnterEventMode FMI2SM_ME_RUNNING
#define FMI2SM_ALLOWED_NewDiscreteStates FMI2SM_EVENT_MODE
#define FMI2SM_ALLOWED_EnterContinuousTimeMode FMI2SM_EVENT_MODE
#define FMI2SM_ALLOWED_CompletedIntegratorStep FMI2SM_CONTINUOUS_TIME_MODE
#define FMI2SM_ALLOWED_SetTime FMI2SM_ME_RUNNING
#define FMI2SM_ALLOWED_SetContinuousStates FMI2SM_CONTINUOUS_TIME_MODE
#define FMI2SM_ALLOWED_GetEventIndicators                                                          \
    (FMI2SM_INITIALIZATION_MODE | FMI2SM_ME_RUNNING | FMI2SM_TERMINATED | FMI2SM_ERROR)
#define FMI2SM_ALLOWED_GetContinuousStates FMI2SM_ALLOWED_GetEventIndicators
#define FMI2SM_ALLOWED_GetDerivatives (FMI2SM_ME_RUNNING | FMI2SM_TERMINATED | FMI2SM_ERROR)
#define FMI2SM_ALLOWED_GetNominalsOfContinuousStates                                              \
    (FMI2SM_INSTANTIATED | FMI2SM_ME_RUNNING | FMI2SM_TERMINATED | FMI2SM_ERROR)

/* The functions whose success moves the instance to another state. */
typedef enum {
    FMI2SM_CALL_OTHER,
    FMI2SM_CALL_INSTANTIATE,
    FMI2SM_CALL_ENTER_INITIALIZATION,
    FMI2SM_CALL_EXIT_INITIALIZATION,    /* co-simulation: to stepComplete */
    FMI2SM_CALL_EXIT_INITIALIZATION_ME, /* Model Exchange: to eventMode */
    FMI2SM_CALL_ENTER_EVENT_MODE,
    FMI2SM_CALL_ENTER_CONTINUOUS_TIME_MODE,
    FMI2SM_CALL_DO_STEP,
    FMI2SM_CALL_CANCEL_STEP,
    FMI2SM_CALL_TERMINATE,
    FMI2SM_CALL_RESET
} fmi2sm_call;

/* A readable name of one state bit, for messages. */
static inline const char *fmi2sm_name(int state) {
    switch (state) {
    case FMI2SM_START_END: return "startAndEnd";
    case FMI2SM_INSTANTIATED: return "instantiated";
    case FMI2SM_INITIALIZATION_MODE: return "initializationMode";
    case FMI2SM_STEP_COMPLETE: return "stepComplete";
    case FMI2SM_STEP_IN_PROGRESS: return "stepInProgress";
    case FMI2SM_STEP_FAILED: return "stepFailed";
    case FMI2SM_STEP_CANCELED: return "stepCanceled";
    case FMI2SM_TERMINATED: return "terminated";
    case FMI2SM_ERROR: return "error";
    case FMI2SM_FATAL: return "fatal";
    case FMI2SM_EVENT_MODE: return "eventMode";
    case FMI2SM_CONTINUOUS_TIME_MODE: return "continuousTimeMode";
    default: return "unknown";
    }
}

/* The message of a call the state does not allow, the same in every airsusp FMU binary:
   "fmi2DoStep: not allowed in state terminated (allowed in: stepComplete)" and how to leave a
   state of failure. */
static inline void fmi2sm_refusal(char *out, size_t n, const char *function, int state, int allowed) {
    size_t used;
    int bit;
    snprintf(out, n, "%s: not allowed in state %s (allowed in: ", function, fmi2sm_name(state));
    for (bit = FMI2SM_START_END; bit <= FMI2SM_LAST_STATE; bit <<= 1) {
        if (!(allowed & bit)) continue;
        used = strlen(out);
        if (used + 1 < n) snprintf(out + used, n - used, "%s%s", out[used - 1] == ' ' ? "" : ", ", fmi2sm_name(bit));
    }
    used = strlen(out);
    if (used + 1 < n)
        snprintf(out + used, n - used, ")%s",
                 state == FMI2SM_STEP_FAILED ? "; after fmi2Discard restore a state saved before the step with "
                                               "fmi2SetFMUstate, or call fmi2Reset"
                 : state == FMI2SM_ERROR ? "; after fmi2Error restore a state saved before it with fmi2SetFMUstate, "
                                           "or call fmi2Reset" : "");
}

/* The state after a refused call: error (the call returned fmi2Error), except that fatal stays fatal. */
static inline int fmi2sm_after_refusal(int state) { return state == FMI2SM_FATAL ? FMI2SM_FATAL : FMI2SM_ERROR; }

/* The state after `call`, made in `state`, returned `status` (an fmi2Status value). */
static inline int fmi2sm_after(int state, fmi2sm_call call, int status) {
    if (status == 4) return FMI2SM_FATAL;
    if (status == 3) return FMI2SM_ERROR;
    switch (call) {
    case FMI2SM_CALL_INSTANTIATE: return FMI2SM_INSTANTIATED;
    case FMI2SM_CALL_ENTER_INITIALIZATION: return FMI2SM_INITIALIZATION_MODE;
    case FMI2SM_CALL_EXIT_INITIALIZATION: return FMI2SM_STEP_COMPLETE;
    case FMI2SM_CALL_EXIT_INITIALIZATION_ME: return FMI2SM_EVENT_MODE;
    case FMI2SM_CALL_ENTER_EVENT_MODE: return FMI2SM_EVENT_MODE;
    case FMI2SM_CALL_ENTER_CONTINUOUS_TIME_MODE: return FMI2SM_CONTINUOUS_TIME_MODE;
    case FMI2SM_CALL_DO_STEP:
        if (status == 2) return FMI2SM_STEP_FAILED;
        if (status == 5) return FMI2SM_STEP_IN_PROGRESS;
        return FMI2SM_STEP_COMPLETE;
    case FMI2SM_CALL_CANCEL_STEP: return FMI2SM_STEP_CANCELED;
    case FMI2SM_CALL_TERMINATE: return FMI2SM_TERMINATED;
    case FMI2SM_CALL_RESET: return FMI2SM_INSTANTIATED;
    default: return state;
    }
}

#endif
