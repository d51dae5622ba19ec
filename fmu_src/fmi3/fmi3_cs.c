/*
 * The FMI 3.0 layer of the native airsusp FMUs: co-simulation here, its values in fmi3_values.c and Model
 * Exchange in fmi3_me.c (both included: one translation unit, one instance serves either).
 *
 * One engine for both versions: the FMI 2.0 layer (fmi2_cs.c) is compiled into this file under
 * internal names (airsusp_fmi2*, exported by no binary), so an FMI 3.0 FMU has the variables, rules,
 * rule texts, statuses, FMU state and stepping of the FMI 2.0 FMU of the same model, and its messages
 * letter for letter with the FMI 3.0 names (fmi3_messages.h). This layer adds what FMI 3.0 has of
 * its own: the calling sequence of fmi3_state_machine.h (checked before the engine is called), the
 * instantiationToken, Float64 / Int32 / Boolean values with nValues, fmi3DoStep's out-parameters
 * (no event handling, no early return: eventModeUsed = false, providesIntermediateUpdate = false),
 * and the refusal of every call of a type, mode or interface the FMU does not provide.
 *
 * Value references are the FMI 2.0 FMU's, already unique across types (one table indexed by them,
 * airsusp_this_fmu, airsusp_interface.h).
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "fmi3_messages.h"
#include "fmi3_state_machine.h"

/* ------------------------------------------------------------------ the FMI 2.0 engine, internal */
#define fmi2Functions_h /* its types, not its exported declarations */
#include "fmi2TypesPlatform.h"
#include "fmi2FunctionTypes.h"
#define fmi2Version "2.0"
#define fmi2GetTypesPlatform airsusp_fmi2GetTypesPlatform
#define fmi2GetVersion airsusp_fmi2GetVersion
#define fmi2SetDebugLogging airsusp_fmi2SetDebugLogging
#define fmi2Instantiate airsusp_fmi2Instantiate
#define fmi2FreeInstance airsusp_fmi2FreeInstance
#define fmi2SetupExperiment airsusp_fmi2SetupExperiment
#define fmi2EnterInitializationMode airsusp_fmi2EnterInitializationMode
#define fmi2ExitInitializationMode airsusp_fmi2ExitInitializationMode
#define fmi2Terminate airsusp_fmi2Terminate
#define fmi2Reset airsusp_fmi2Reset
#define fmi2GetReal airsusp_fmi2GetReal
#define fmi2GetInteger airsusp_fmi2GetInteger
#define fmi2GetBoolean airsusp_fmi2GetBoolean
#define fmi2GetString airsusp_fmi2GetString
#define fmi2SetReal airsusp_fmi2SetReal
#define fmi2SetInteger airsusp_fmi2SetInteger
#define fmi2SetBoolean airsusp_fmi2SetBoolean
#define fmi2SetString airsusp_fmi2SetString
#define fmi2GetFMUstate airsusp_fmi2GetFMUstate
#define fmi2SetFMUstate airsusp_fmi2SetFMUstate
#define fmi2FreeFMUstate airsusp_fmi2FreeFMUstate
#define fmi2SerializedFMUstateSize airsusp_fmi2SerializedFMUstateSize
#define fmi2SerializeFMUstate airsusp_fmi2SerializeFMUstate
#define fmi2DeSerializeFMUstate airsusp_fmi2DeSerializeFMUstate
#define fmi2GetDirectionalDerivative airsusp_fmi2GetDirectionalDerivative
#define fmi2SetRealInputDerivatives airsusp_fmi2SetRealInputDerivatives
#define fmi2GetRealOutputDerivatives airsusp_fmi2GetRealOutputDerivatives
#define fmi2DoStep airsusp_fmi2DoStep
#define fmi2CancelStep airsusp_fmi2CancelStep
#define fmi2GetStatus airsusp_fmi2GetStatus
#define fmi2GetRealStatus airsusp_fmi2GetRealStatus
#define fmi2GetIntegerStatus airsusp_fmi2GetIntegerStatus
#define fmi2GetBooleanStatus airsusp_fmi2GetBooleanStatus
#define fmi2GetStringStatus airsusp_fmi2GetStringStatus
#define fmi2EnterEventMode airsusp_fmi2EnterEventMode
#define fmi2NewDiscreteStates airsusp_fmi2NewDiscreteStates
#define fmi2EnterContinuousTimeMode airsusp_fmi2EnterContinuousTimeMode
#define fmi2CompletedIntegratorStep airsusp_fmi2CompletedIntegratorStep
#define fmi2SetTime airsusp_fmi2SetTime
#define fmi2SetContinuousStates airsusp_fmi2SetContinuousStates
#define fmi2GetDerivatives airsusp_fmi2GetDerivatives
#define fmi2GetEventIndicators airsusp_fmi2GetEventIndicators
#define fmi2GetContinuousStates airsusp_fmi2GetContinuousStates
#define fmi2GetNominalsOfContinuousStates airsusp_fmi2GetNominalsOfContinuousStates
/* the last value reference of an FMI 3.0 FMU: time (AIRSUSP_N_VARIABLES), then one per event indicator, so
   that the engine's "no value reference of this FMU (0 to N)" names the FMI 3.0 range */
#define AIRSUSP_LAST_VR (AIRSUSP_N_VARIABLES + AIRSUSP_N_EVENT_INDICATORS)
#include "fmi2_cs.c"

/* ------------------------------------------------------------------ the FMI 3.0 instance */
typedef struct {
    instance *engine; /* the FMI 2.0 instance that holds the model, its values and its state */
    int sm;           /* FMI3SM_*: the FMI 3.0 calling-sequence state */
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
    int logging_on;
} instance3;

/* the FMI 3.0 state of an FMI 2.0 co-simulation state (after a restored FMU state or a reset) */
static int state_of_engine(int sm2) {
    switch (sm2) {
    case FMI2SM_INSTANTIATED: return FMI3SM_INSTANTIATED;
    case FMI2SM_INITIALIZATION_MODE: return FMI3SM_INITIALIZATION_MODE;
    case FMI2SM_STEP_COMPLETE: return FMI3SM_STEP_MODE;
    case FMI2SM_STEP_FAILED: return FMI3SM_STEP_DISCARDED;
    case FMI2SM_EVENT_MODE: return FMI3SM_EVENT_MODE;
    case FMI2SM_CONTINUOUS_TIME_MODE: return FMI3SM_CONTINUOUS_TIME_MODE;
    case FMI2SM_TERMINATED: return FMI3SM_TERMINATED;
    case FMI2SM_FATAL: return FMI3SM_FATAL;
    default: return FMI3SM_ERROR;
    }
}

/* A message to the host, with the FMI 2.0 names of the engine's texts renamed to FMI 3.0's. */
static void log3(fmi3InstanceEnvironment env, fmi3LogMessageCallback log, int logging_on, fmi3Status status,
                 const char *category, const char *text) {
    char renamed[4 * AIRSUSP_TEXT];
    if (!log || (status < fmi3Warning && !logging_on)) return;
    fmi3msg_rename(text, renamed, sizeof renamed);
    log(env, status, category, renamed);
}

/* The engine's logger: its (already filtered) messages go to the FMI 3.0 host. */
static void engine_logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                          fmi2String message, ...) {
    const instance3 *c = (const instance3 *)env;
    char text[4 * AIRSUSP_TEXT];
    va_list ap;
    (void)name;
    va_start(ap, message);
    vsnprintf(text, sizeof text, message, ap);
    va_end(ap);
    log3(c->env, c->log, 1, (fmi3Status)status, category, text);
}

static fmi3Status done(instance3 *c, fmi3sm_call call, int status) {
    c->sm = fmi3sm_after(c->sm, call, status);
    return (fmi3Status)status;
}

/* Refuse a call with fmi3Error and a message (a format of fmi3_messages.h): both machines go to error. */
static fmi3Status refuse3(instance3 *c, const char *fmt, ...) {
    char text[2 * AIRSUSP_TEXT];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    log3(c->env, c->log, c->engine->logging_on, fmi3Error, "logStatusError", text);
    c->engine->sm = fmi2sm_after_refusal(c->engine->sm);
    c->sm = fmi3sm_after_refusal(c->sm);
    return fmi3Error;
}

static int allowed3(instance3 *c, int states, const char *function) {
    char text[512];
    if (c->sm & states) return 1;
    fmi3sm_refusal(text, sizeof text, function, c->sm, states);
    refuse3(c, "%s", text);
    return 0;
}

#define BEGIN3(function, states)                                                                       \
    instance3 *c = (instance3 *)instance_;                                                             \
    if (!c) return fmi3Error;                                                                          \
    if (!allowed3(c, states, "fmi3" #function)) return fmi3Error

#define REQUIRE3(cond, function, what) \
    if (!(cond)) return refuse3(c, FMI3MSG_NULL, "fmi3" #function, what)

/* ------------------------------------------------------------------ version, logging, life cycle */
const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance_, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    int status;
    BEGIN3(SetDebugLogging, FMI3SM_ALLOWED_SetDebugLogging);
    status = airsusp_fmi2SetDebugLogging(c->engine, loggingOn ? fmi2True : fmi2False, nCategories, categories);
    if (status == fmi2OK) c->logging_on = loggingOn;
    return done(c, FMI3SM_CALL_OTHER, status);
}

static void no_instance(fmi3InstanceEnvironment env, fmi3LogMessageCallback log, const char *problem) {
    char text[AIRSUSP_TEXT];
    snprintf(text, sizeof text, FMI3MSG_INSTANTIATE, AIRSUSP_MODEL_IDENTIFIER, problem);
    log3(env, log, 1, fmi3Error, "logStatusError", text);
}

/* A new FMI 3.0 instance of either interface over an FMI 2.0 engine of fmi2_type, its log relayed; its state
   machine after the successful instantiation call `call`. NULL when the engine refuses (it has logged why). */
static instance3 *new_instance3(fmi3String instanceName, fmi2Type fmi2_type, fmi3String instantiationToken,
                                fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                fmi3InstanceEnvironment instanceEnvironment, fmi3LogMessageCallback logMessage,
                                fmi3sm_call call) {
    instance3 *c = (instance3 *)calloc(1, sizeof *c);
    fmi2CallbackFunctions cb;
    if (!c) return NULL;
    c->env = instanceEnvironment;
    c->log = logMessage;
    c->logging_on = loggingOn;
    memset(&cb, 0, sizeof cb);
    cb.logger = engine_logger;
    cb.componentEnvironment = c;
    c->engine = (instance *)airsusp_fmi2Instantiate(instanceName, fmi2_type, instantiationToken, resourcePath, &cb,
                                                    visible ? fmi2True : fmi2False, loggingOn ? fmi2True : fmi2False);
    if (!c->engine) {
        free(c);
        return NULL;
    }
    c->sm = fmi3sm_after(FMI3SM_START_END, call, fmi3OK);
    return c;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    char text[256];
    (void)earlyReturnAllowed; /* a step never returns early: allowed or not, nothing changes */
    (void)requiredIntermediateVariables;
    (void)intermediateUpdate;
    if (eventModeUsed) {
        no_instance(instanceEnvironment, logMessage, FMI3MSG_EVENT_MODE);
        return NULL;
    }
    if (nRequiredIntermediateVariables > 0) {
        snprintf(text, sizeof text, FMI3MSG_INTERMEDIATE, (unsigned long)nRequiredIntermediateVariables);
        no_instance(instanceEnvironment, logMessage, text);
        return NULL;
    }
    return new_instance3(instanceName, fmi2CoSimulation, instantiationToken, resourcePath, visible, loggingOn,
                         instanceEnvironment, logMessage, FMI3SM_CALL_INSTANTIATE_CS);
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption) {
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    no_instance(instanceEnvironment, logMessage, "provides no scheduled execution (its modelDescription has no "
                                                 "<ScheduledExecution>): instantiate it with fmi3InstantiateCoSimulation");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance_) {
    instance3 *c = (instance3 *)instance_;
    if (!c || !allowed3(c, FMI3SM_ALLOWED_FreeInstance, "fmi3FreeInstance")) return;
    airsusp_fmi2FreeInstance(c->engine);
    free(c);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance_, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    int status;
    BEGIN3(EnterInitializationMode, FMI3SM_ALLOWED_EnterInitializationMode);
    status = airsusp_fmi2SetupExperiment(c->engine, toleranceDefined ? fmi2True : fmi2False, tolerance, startTime,
                                         stopTimeDefined ? fmi2True : fmi2False, stopTime);
    if (status <= fmi2Warning) status = airsusp_fmi2EnterInitializationMode(c->engine);
    return done(c, FMI3SM_CALL_ENTER_INITIALIZATION, status);
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance_) {
    BEGIN3(ExitInitializationMode, FMI3SM_ALLOWED_ExitInitializationMode);
    return done(c, c->engine->me ? FMI3SM_CALL_EXIT_INITIALIZATION_ME : FMI3SM_CALL_EXIT_INITIALIZATION_CS,
                airsusp_fmi2ExitInitializationMode(c->engine));
}

fmi3Status fmi3Terminate(fmi3Instance instance_) {
    BEGIN3(Terminate, FMI3SM_ALLOWED_Terminate);
    return done(c, FMI3SM_CALL_TERMINATE, airsusp_fmi2Terminate(c->engine));
}

fmi3Status fmi3Reset(fmi3Instance instance_) {
    BEGIN3(Reset, FMI3SM_ALLOWED_Reset);
    return done(c, FMI3SM_CALL_RESET, airsusp_fmi2Reset(c->engine));
}

/* A call this FMU does not provide, in a state that allows it: fmi3Error naming what is missing. */
static fmi3Status not_provided(instance3 *c, const char *function, const char *what) {
    return refuse3(c, FMI3MSG_NOT_PROVIDED, function, what);
}

#define NOT_PROVIDED_AS(function, table, what)                                                         \
    BEGIN3(function, FMI3SM_ALLOWED_##table);                                                          \
    return not_provided(c, "fmi3" #function, what)
#define NOT_PROVIDED(function, what) NOT_PROVIDED_AS(function, function, what)

#include "fmi3_values.c"

/* ------------------------------------------------------------------ FMU state */
fmi3Status fmi3GetFMUState(fmi3Instance instance_, fmi3FMUState *FMUState) {
    BEGIN3(GetFMUState, FMI3SM_ALLOWED_GetFMUState);
    return done(c, FMI3SM_CALL_OTHER, airsusp_fmi2GetFMUstate(c->engine, FMUState));
}

fmi3Status fmi3SetFMUState(fmi3Instance instance_, fmi3FMUState FMUState) {
    int status;
    BEGIN3(SetFMUState, FMI3SM_ALLOWED_SetFMUState);
    status = airsusp_fmi2SetFMUstate(c->engine, FMUState);
    if (status <= fmi2Warning) c->sm = state_of_engine(c->engine->sm); /* the state's calling-sequence state */
    return done(c, FMI3SM_CALL_OTHER, status);
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance_, fmi3FMUState *FMUState) {
    BEGIN3(FreeFMUState, FMI3SM_ALLOWED_FreeFMUState);
    return done(c, FMI3SM_CALL_OTHER, airsusp_fmi2FreeFMUstate(c->engine, FMUState));
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance_, fmi3FMUState FMUState, size_t *size) {
    BEGIN3(SerializedFMUStateSize, FMI3SM_ALLOWED_SerializedFMUStateSize);
    return done(c, FMI3SM_CALL_OTHER, airsusp_fmi2SerializedFMUstateSize(c->engine, FMUState, size));
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance_, fmi3FMUState FMUState, fmi3Byte serializedState[],
                                 size_t size) {
    BEGIN3(SerializeFMUState, FMI3SM_ALLOWED_SerializeFMUState);
    return done(c, FMI3SM_CALL_OTHER, airsusp_fmi2SerializeFMUstate(c->engine, FMUState, (fmi2Byte *)serializedState,
                                                                     size));
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance_, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState) {
    BEGIN3(DeserializeFMUState, FMI3SM_ALLOWED_DeserializeFMUState);
    return done(c, FMI3SM_CALL_OTHER, airsusp_fmi2DeSerializeFMUstate(c->engine, (const fmi2Byte *)serializedState,
                                                                       size, FMUState));
}

/* ------------------------------------------------------------------ derivatives (not provided) */
fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance_, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                        size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    BEGIN3(GetDirectionalDerivative, FMI3SM_ALLOWED_GetDirectionalDerivative);
    (void)nSeed; (void)nSensitivity;
    /* the engine words the refusal (providesDirectionalDerivative is false) */
    return done(c, FMI3SM_CALL_OTHER, airsusp_fmi2GetDirectionalDerivative(c->engine, unknowns, nUnknowns, knowns,
                                                                            nKnowns, seed, sensitivity));
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance_, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed; (void)sensitivity;
    (void)nSensitivity;
    NOT_PROVIDED(GetAdjointDerivative, "providesAdjointDerivatives is false");
}

fmi3Status fmi3SetInputDerivatives(fmi3Instance instance_, const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, const fmi3Int32 orders[], const fmi3Float64 values[],
                                   size_t nValues) {
    BEGIN3(SetInputDerivatives, FMI3SM_ALLOWED_SetInputDerivatives);
    (void)nValues;
    return done(c, FMI3SM_CALL_OTHER, airsusp_fmi2SetRealInputDerivatives(c->engine, valueReferences,
                                                                           nValueReferences, orders, values));
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance_, const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, const fmi3Int32 orders[], fmi3Float64 values[],
                                    size_t nValues) {
    BEGIN3(GetOutputDerivatives, FMI3SM_ALLOWED_GetOutputDerivatives);
    (void)nValues;
    return done(c, FMI3SM_CALL_OTHER, airsusp_fmi2GetRealOutputDerivatives(c->engine, valueReferences,
                                                                            nValueReferences, orders, values));
}

/* ------------------------------------------------------------------ configuration, clocks (none) */
fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance_) {
    NOT_PROVIDED(EnterConfigurationMode, "it has no structural parameter");
}
fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance_) {
    NOT_PROVIDED(ExitConfigurationMode, "it has no structural parameter");
}

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance_, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[]) {
    (void)valueReferences; (void)nValueReferences; (void)intervals; (void)qualifiers;
    NOT_PROVIDED_AS(GetIntervalDecimal, Clocks, "it has no clock");
}
fmi3Status fmi3GetIntervalFraction(fmi3Instance instance_, const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[],
                                   fmi3IntervalQualifier qualifiers[]) {
    (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions; (void)qualifiers;
    NOT_PROVIDED_AS(GetIntervalFraction, Clocks, "it has no clock");
}
fmi3Status fmi3GetShiftDecimal(fmi3Instance instance_, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, fmi3Float64 shifts[]) {
    (void)valueReferences; (void)nValueReferences; (void)shifts;
    NOT_PROVIDED_AS(GetShiftDecimal, Clocks, "it has no clock");
}
fmi3Status fmi3GetShiftFraction(fmi3Instance instance_, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[]) {
    (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions;
    NOT_PROVIDED_AS(GetShiftFraction, Clocks, "it has no clock");
}
fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance_, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, const fmi3Float64 intervals[]) {
    (void)valueReferences; (void)nValueReferences; (void)intervals;
    NOT_PROVIDED_AS(SetIntervalDecimal, Clocks, "it has no clock");
}
fmi3Status fmi3SetIntervalFraction(fmi3Instance instance_, const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, const fmi3UInt64 counters[],
                                   const fmi3UInt64 resolutions[]) {
    (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions;
    NOT_PROVIDED_AS(SetIntervalFraction, Clocks, "it has no clock");
}
fmi3Status fmi3SetShiftDecimal(fmi3Instance instance_, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, const fmi3Float64 shifts[]) {
    (void)valueReferences; (void)nValueReferences; (void)shifts;
    NOT_PROVIDED_AS(SetShiftDecimal, Clocks, "it has no clock");
}
fmi3Status fmi3SetShiftFraction(fmi3Instance instance_, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) {
    (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions;
    NOT_PROVIDED_AS(SetShiftFraction, Clocks, "it has no clock");
}
fmi3Status fmi3ActivateModelPartition(fmi3Instance instance_, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime) {
    (void)clockReference; (void)activationTime;
    NOT_PROVIDED(ActivateModelPartition, "it has no model partition");
}

fmi3Status fmi3EnterStepMode(fmi3Instance instance_) { NOT_PROVIDED(EnterStepMode, "hasEventMode is false"); }

/* ------------------------------------------------------------------ stepping */
fmi3Status fmi3DoStep(fmi3Instance instance_, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *eventHandlingNeeded,
                      fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    int status;
    BEGIN3(DoStep, FMI3SM_ALLOWED_DoStep);
    REQUIRE3(eventHandlingNeeded && terminateSimulation && earlyReturn && lastSuccessfulTime, DoStep,
             "an out-parameter (eventHandlingNeeded, terminateSimulation, earlyReturn or lastSuccessfulTime)");
    status = airsusp_fmi2DoStep(c->engine, currentCommunicationPoint, communicationStepSize,
                                noSetFMUStatePriorToCurrentPoint ? fmi2True : fmi2False);
    *eventHandlingNeeded = fmi3False; /* no event mode: the step handles the end stops and the tyre itself */
    *terminateSimulation = fmi3False; /* a discarded step can be retried shorter; an error needs fmi3Reset */
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = c->engine->s.time;
    return done(c, FMI3SM_CALL_DO_STEP, status);
}

#include "fmi3_me.c"
