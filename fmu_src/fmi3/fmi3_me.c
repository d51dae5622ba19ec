/*
 * The FMI 3.0 Model Exchange half of the native layer. fmi3_cs.c includes this file at its end: both
 * interfaces share the FMI 3.0 instance and its engine, the FMI 2.0 layer (fmi2_cs.c and the parts it
 * includes, under internal names), so a host compiles fmi3_cs.c only (this file is in sources/ but not a
 * SourceFile of buildDescription.xml).
 *
 * Each FMI 3.0 Model Exchange call is the FMI 2.0 one after the FMI 3.0 state machine's check:
 * fmi3UpdateDiscreteStates is fmi2NewDiscreteStates (its out-parameters from the event info),
 * fmi3GetContinuousStateDerivatives is fmi2GetDerivatives; states, derivatives, event indicators,
 * nominals, statuses and messages are the FMI 2.0 FMU's, with the FMI 3.0 names. What FMI 3.0 has
 * of its own: the event indicators are variables (Float64, causality local, the value references
 * after time's), and derivatives and event indicators can be read in initialization mode.
 */

/* an ME-only call on a co-simulation instance: refused as the engine refuses it */
#define BEGIN_ME3(function)                                                                            \
    BEGIN3(function, FMI3SM_ALLOWED_##function);                                                        \
    if (!c->engine->me) return refuse3(c, FMI2MSG_NOT_MODEL_EXCHANGE, "fmi3" #function)

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    return new_instance3(instanceName, fmi2ModelExchange, instantiationToken, resourcePath, visible, loggingOn,
                         instanceEnvironment, logMessage, FMI3SM_CALL_INSTANTIATE_ME);
}

/* ------------------------------------------------------------------ modes */
fmi3Status fmi3EnterEventMode(fmi3Instance instance_) {
    BEGIN3(EnterEventMode, FMI3SM_ALLOWED_EnterEventMode);
    if (!c->engine->me) return not_provided(c, "fmi3EnterEventMode", "hasEventMode is false");
    return done(c, FMI3SM_CALL_ENTER_EVENT_MODE, airsusp_fmi2EnterEventMode(c->engine));
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance_, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime) {
    fmi2EventInfo info;
    int status;
    BEGIN_ME3(UpdateDiscreteStates);
    REQUIRE3(discreteStatesNeedUpdate && terminateSimulation && nominalsOfContinuousStatesChanged &&
             valuesOfContinuousStatesChanged && nextEventTimeDefined && nextEventTime, UpdateDiscreteStates,
             "an out-parameter");
    memset(&info, 0, sizeof info);
    status = airsusp_fmi2NewDiscreteStates(c->engine, &info);
    *discreteStatesNeedUpdate = info.newDiscreteStatesNeeded != fmi2False;
    *terminateSimulation = info.terminateSimulation != fmi2False;
    *nominalsOfContinuousStatesChanged = info.nominalsOfContinuousStatesChanged != fmi2False;
    *valuesOfContinuousStatesChanged = info.valuesOfContinuousStatesChanged != fmi2False;
    *nextEventTimeDefined = info.nextEventTimeDefined != fmi2False;
    *nextEventTime = info.nextEventTime;
    return done(c, FMI3SM_CALL_OTHER, status);
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance_) {
    BEGIN_ME3(EnterContinuousTimeMode);
    return done(c, FMI3SM_CALL_ENTER_CONTINUOUS_TIME_MODE, airsusp_fmi2EnterContinuousTimeMode(c->engine));
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance_, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation) {
    fmi2Boolean event = fmi2False, terminate = fmi2False;
    int status;
    BEGIN_ME3(CompletedIntegratorStep);
    REQUIRE3(enterEventMode && terminateSimulation, CompletedIntegratorStep, "enterEventMode or terminateSimulation");
    status = airsusp_fmi2CompletedIntegratorStep(c->engine, noSetFMUStatePriorToCurrentPoint ? fmi2True : fmi2False,
                                                 &event, &terminate);
    *enterEventMode = event != fmi2False;
    *terminateSimulation = terminate != fmi2False;
    return done(c, FMI3SM_CALL_OTHER, status);
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance_) {
    NOT_PROVIDED(EvaluateDiscreteStates, "providesEvaluateDiscreteStates is false");
}

/* ------------------------------------------------------------------ time, states, derivatives, indicators */
fmi3Status fmi3SetTime(fmi3Instance instance_, fmi3Float64 time) {
    BEGIN_ME3(SetTime);
    return done(c, FMI3SM_CALL_OTHER, airsusp_fmi2SetTime(c->engine, time));
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance_, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    BEGIN_ME3(SetContinuousStates);
    return done(c, FMI3SM_CALL_OTHER, airsusp_fmi2SetContinuousStates(c->engine, continuousStates, nContinuousStates));
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance_, fmi3Float64 continuousStates[], size_t nContinuousStates) {
    BEGIN_ME3(GetContinuousStates);
    return done(c, FMI3SM_CALL_OTHER, airsusp_fmi2GetContinuousStates(c->engine, continuousStates, nContinuousStates));
}

/* parameters that break a rule (current_model reported them): fmi3Error, both machines in error */
static fmi3Status model_refused(instance3 *c) {
    c->engine->sm = fmi2sm_after_refusal(c->engine->sm);
    return done(c, FMI3SM_CALL_OTHER, fmi3Error);
}

/* In initialization mode (FMI 3.0 allows it, FMI 2.0 does not) the derivatives of the model built from the
   parameters set so far; in the other states the engine's. */
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance_, fmi3Float64 derivatives[],
                                             size_t nContinuousStates) {
    airsusp_assembly *tmp, *m;
    airsusp_error err;
    int status = fmi2OK;
    BEGIN_ME3(GetContinuousStateDerivatives);
    if (c->sm != FMI3SM_INITIALIZATION_MODE)
        return done(c, FMI3SM_CALL_OTHER, airsusp_fmi2GetDerivatives(c->engine, derivatives, nContinuousStates));
    REQUIRE3(derivatives, GetContinuousStateDerivatives, "derivatives");
    if (nContinuousStates != (size_t)AIRSUSP_N_STATES)
        return refuse3(c, FMI2MSG_COUNT, "fmi3GetContinuousStateDerivatives", "nContinuousStates",
                       (unsigned long)nContinuousStates, (unsigned long)AIRSUSP_N_STATES);
    if (!(m = current_model(c->engine, &tmp))) return model_refused(c);
    if (airsusp_derivatives(m, c->engine->s.w, c->engine->s.dw, derivatives, &err) != AIRSUSP_OK) {
        report(c->engine, fmi2Discard, 0, "fmi2GetDerivatives at initialization: %s", err.text);
        status = fmi2Discard;
    }
    free(tmp);
    return done(c, FMI3SM_CALL_OTHER, status);
}

/* FMI 3.0 reads the nominals in initialization mode too (FMI 2.0 before it, not in it): the model of the
   parameters set so far there; in the other states the engine's. */
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance_, fmi3Float64 nominals[],
                                             size_t nContinuousStates) {
    airsusp_assembly *tmp, *m;
    BEGIN_ME3(GetNominalsOfContinuousStates);
    if (c->sm != FMI3SM_INITIALIZATION_MODE)
        return done(c, FMI3SM_CALL_OTHER, airsusp_fmi2GetNominalsOfContinuousStates(c->engine, nominals,
                                                                                     nContinuousStates));
    REQUIRE3(nominals, GetNominalsOfContinuousStates, "nominals");
    if (nContinuousStates != (size_t)AIRSUSP_N_STATES)
        return refuse3(c, FMI2MSG_COUNT, "fmi3GetNominalsOfContinuousStates", "nContinuousStates",
                       (unsigned long)nContinuousStates, (unsigned long)AIRSUSP_N_STATES);
    if (!(m = current_model(c->engine, &tmp))) return model_refused(c);
    airsusp_nominals(m, nominals);
    free(tmp);
    return done(c, FMI3SM_CALL_OTHER, fmi3OK);
}

/* The event indicators of the model now (before initialization: of the parameters set so far); 0 when the
   parameters break a rule (reported). */
static int indicators_now(instance3 *c, double z[]) {
    airsusp_assembly *tmp, *m = current_model(c->engine, &tmp);
    if (!m) return 0;
    if (AIRSUSP_N_EVENT_INDICATORS) airsusp_event_indicators(m, c->engine->s.w, c->engine->s.dw, z);
    free(tmp);
    return 1;
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance_, fmi3Float64 eventIndicators[], size_t nEventIndicators) {
    BEGIN_ME3(GetEventIndicators);
    return done(c, FMI3SM_CALL_OTHER, airsusp_fmi2GetEventIndicators(c->engine, eventIndicators, nEventIndicators));
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance_, size_t *nEventIndicators) {
    BEGIN_ME3(GetNumberOfEventIndicators);
    REQUIRE3(nEventIndicators, GetNumberOfEventIndicators, "nEventIndicators");
    *nEventIndicators = AIRSUSP_N_EVENT_INDICATORS;
    return done(c, FMI3SM_CALL_OTHER, fmi3OK);
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance_, size_t *nContinuousStates) {
    BEGIN_ME3(GetNumberOfContinuousStates);
    REQUIRE3(nContinuousStates, GetNumberOfContinuousStates, "nContinuousStates");
    *nContinuousStates = AIRSUSP_N_STATES;
    return done(c, FMI3SM_CALL_OTHER, fmi3OK);
}
