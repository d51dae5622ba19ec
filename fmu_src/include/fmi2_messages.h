/*
 * The messages of a misused FMI call, one table for every airsusp FMU binary.
 *
 * The pythonfmu kind's status layer (status_shim.c) and the native kind's FMI layer (fmi2_cs.c)
 * both refuse a misused call with these texts and these statuses, so a master reads the same
 * message whichever kind it loaded (tests/test_misuse_messages.py compares them letter for
 * letter). A call the state machine does not allow is worded by fmi2sm_refusal
 * (fmi2_state_machine.h). With the texts live the checks they report, so both kinds check alike:
 * how far a step may start from the instance's time, the log categories, the GUID fmi2Instantiate
 * is given, and numbers shown as Python's repr shows them (as the model's messages do). The header of a serialized FMU state and
 * its checks are airsusp_state.h's, shared the same way.
 *
 * Every message is fmi2Error, except FMI2MSG_STATUS_KIND (fmi2Discard). C99, no FMI types.
 */
#ifndef AIRSUSP_FMI2_MESSAGES_H
#define AIRSUSP_FMI2_MESSAGES_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2_state_machine.h"

/* ------------------------------------------------------------------ the table */
/* fmi2DoStep from another time: currentCommunicationPoint, the instance's time, the tolerance [s] */
#define FMI2MSG_STEP_TIME                                                                                   \
    "fmi2DoStep: currentCommunicationPoint = %s s is not the instance's time %s s (they may differ by %s s " \
    "of rounding); to go back, restore a state saved at that time with fmi2SetFMUstate"
/* fmi2DoStep past a stopTime fmi2SetupExperiment defined: the step's end, stopTime, the tolerance [s] (the FMI 2.0
   standard: "if the environment tries to compute past stopTime the FMU has to return fmi2Error") */
#define FMI2MSG_PAST_STOP_TIME                                                                              \
    "fmi2DoStep: the step ends at t = %s s, after stopTime = %s s (fmi2SetupExperiment; they may differ by " \
    "%s s of rounding)"
/* fmi2SetupExperiment: startTime; stopTime, startTime [s] */
#define FMI2MSG_START_TIME "fmi2SetupExperiment: startTime = %s s is not a finite number"
#define FMI2MSG_STOP_TIME "fmi2SetupExperiment: stopTime = %s s is before startTime = %s s"
/* fmi2SetDebugLogging: the index (unsigned long) and the name of a category the FMU does not declare */
#define FMI2MSG_CATEGORIES "logStatusWarning, logStatusDiscard, logStatusError, logStatusFatal, logAll"
#define FMI2MSG_CATEGORY \
    "fmi2SetDebugLogging: categories[%lu] = \"%s\" is not a log category of this FMU (" FMI2MSG_CATEGORIES ")"
/* fmi2Instantiate of the native kind (the model identifier first): an fmuType it does not have */
#define FMI2MSG_FMU_TYPE \
    "%s has co-simulation and Model Exchange: fmi2Type must be fmi2CoSimulation or fmi2ModelExchange"
/* fmi2Instantiate of either kind (the model identifier first): a GUID that is not its own (the one given,
   quoted or NULL, then its own); fmi2msg_guid_problem checks and words it */
#define FMI2MSG_GUID \
    "%s was given fmuGUID = %s, which is not its own GUID \"%s\" (the guid of its modelDescription.xml)"
/* a pointer argument the call cannot do without: the function, then one of the FMI2MSG_NULL_* */
#define FMI2MSG_NULL "%s: %s"
#define FMI2MSG_NULL_VALUES "vr or value is NULL but nvr > 0"
#define FMI2MSG_NULL_CATEGORIES "categories is NULL but nCategories > 0"
#define FMI2MSG_NULL_STATE "FMUstate is NULL"
#define FMI2MSG_NULL_SIZE "size is NULL"
#define FMI2MSG_NULL_BYTES "serializedState is NULL"
#define FMI2MSG_NULL_VALUE "value is NULL"
/* an FMU state that is not one this FMU made (or was freed): the function */
#define FMI2MSG_NOT_A_STATE "%s: not a state of this FMU (NULL, freed, or from another FMU)"
#define FMI2MSG_NOT_A_STATE_TO_OVERWRITE \
    "fmi2GetFMUstate: *FMUstate is not a state of this FMU (pass NULL for a new one)"
#define FMI2MSG_OUT_OF_MEMORY "%s: out of memory"
/* fmi2SerializeFMUstate into fewer bytes than the state needs: given, needed (unsigned long) */
#define FMI2MSG_SHORT_BUFFER \
    "fmi2SerializeFMUstate: size = %lu bytes is less than the %lu that fmi2SerializedFMUstateSize gives"
/* fmi2DeSerializeFMUstate: the number of bytes (unsigned long), then why (fmi2msg_serial_problem) */
#define FMI2MSG_NOT_SERIALIZED "fmi2DeSerializeFMUstate: %lu bytes are not a serialized state of this FMU: %s"
#define FMI2MSG_NO_DIRECTIONAL_DERIVATIVE \
    "fmi2GetDirectionalDerivative: not provided by this FMU (providesDirectionalDerivative is false)"
#define FMI2MSG_NO_INPUT_DERIVATIVES                                                                        \
    "fmi2SetRealInputDerivatives: not provided by this FMU (canInterpolateInputs is false; give the "       \
    "input's rate through its own input variable)"
#define FMI2MSG_NO_OUTPUT_DERIVATIVES \
    "fmi2GetRealOutputDerivatives: not provided by this FMU (maxOutputDerivativeOrder is 0)"
/* Model Exchange (native kind): the function, then what it is about */
#define FMI2MSG_NOT_MODEL_EXCHANGE \
    "%s: a co-simulation instance has no Model Exchange calls (instantiate it with fmi2ModelExchange)"
#define FMI2MSG_COUNT "%s: %s = %lu, but this FMU has %lu"
#define FMI2MSG_BEFORE_INITIALIZATION "%s: the model exists after fmi2ExitInitializationMode"
#define FMI2MSG_NOT_SETTABLE \
    "value reference %u (%s) is a %s of the Model Exchange interface: it is set by fmi2SetContinuousStates, " \
    "not fmi2SetReal"
#define FMI2MSG_STATE_VALUE "%s: state %lu (%s) = %s is not a finite number"
#define FMI2MSG_JACOBIAN_VR "fmi2GetDirectionalDerivative: value reference %u (%s) is not %s"
/* fmi2Get*Status of a kind the FMU has no value for (fmi2Discard): the function, the kind */
#define FMI2MSG_STATUS_KIND "%s: status kind %d is not available from this FMU (it never returns fmi2Pending)"

/* ------------------------------------------------------------------ what the messages report */
/* A number as Python's repr shows it: the shortest digits that read back to the same double, fixed
   notation for 1e-4 <= |v| < 1e16 ("5.0", "0.001", "1e-05", "nan"). */
static inline void fmi2msg_repr(double v, char *buf, size_t n) {
    char tmp[40], digits[24], out[64];
    int p, exp10, nd = 0, k = 0, i;
    const char *s;
    if (isnan(v)) { snprintf(buf, n, "nan"); return; }
    if (isinf(v)) { snprintf(buf, n, v > 0 ? "inf" : "-inf"); return; }
    if (v == 0.0) { snprintf(buf, n, signbit(v) ? "-0.0" : "0.0"); return; }
    for (p = 1; p <= 17; p++) {
        snprintf(tmp, sizeof tmp, "%.*e", p - 1, v);
        if (strtod(tmp, NULL) == v) break;
    }
    s = tmp; /* [-]d[.ddd]e[+-]xx */
    if (*s == '-') { out[k++] = '-'; s++; }
    for (; *s && *s != 'e'; s++)
        if (*s != '.') digits[nd++] = *s;
    digits[nd] = '\0';
    exp10 = atoi(s + 1);
    if (exp10 >= -4 && exp10 < 16) {
        if (exp10 < 0) {
            out[k++] = '0'; out[k++] = '.';
            for (i = 0; i < -exp10 - 1; i++) out[k++] = '0';
            for (i = 0; i < nd; i++) out[k++] = digits[i];
        } else {
            for (i = 0; i <= exp10; i++) out[k++] = i < nd ? digits[i] : '0';
            out[k++] = '.';
            if (nd > exp10 + 1)
                for (i = exp10 + 1; i < nd; i++) out[k++] = digits[i];
            else
                out[k++] = '0';
        }
        out[k] = '\0';
    } else {
        out[k++] = digits[0];
        if (nd > 1) {
            out[k++] = '.';
            for (i = 1; i < nd; i++) out[k++] = digits[i];
        }
        snprintf(out + k, sizeof out - (size_t)k, "e%c%02d", exp10 < 0 ? '-' : '+', abs(exp10));
    }
    snprintf(buf, n, "%s", out);
}

/* How far a step's currentCommunicationPoint may be from the instance's time [s]: the rounding a
   master accumulates over many steps (1e-9 relative to max(1, |t|)) plus a few ulps. */
static inline double fmi2msg_time_tolerance(double t) { return 1e-9 * fmax(1.0, fabs(t)) + 4.0 * ldexp(fabs(t), -52); }

/* The message of a step from another time than the instance's `now` (the tolerance to 3 digits: its ulps are
   no news to a reader). */
static inline void fmi2msg_step_time(char *out, size_t n, double t, double now) {
    char a[40], b[40], tol[40];
    fmi2msg_repr(t, a, sizeof a);
    fmi2msg_repr(now, b, sizeof b);
    snprintf(tol, sizeof tol, "%.3g", fmi2msg_time_tolerance(now));
    snprintf(out, n, FMI2MSG_STEP_TIME, a, b, tol);
}

/* Does a step ending at `end` pass the stopTime `stop` that fmi2SetupExperiment defined (`defined`), beyond
   the rounding fmi2msg_time_tolerance allows a master's clock? Then 1 and FMI2MSG_PAST_STOP_TIME into out[n]. */
static inline int fmi2msg_past_stop(char *out, size_t n, int defined, double stop, double end) {
    char a[40], b[40], tol[40];
    if (!defined || !(end > stop + fmi2msg_time_tolerance(stop))) return 0;
    fmi2msg_repr(end, a, sizeof a);
    fmi2msg_repr(stop, b, sizeof b);
    snprintf(tol, sizeof tol, "%.3g", fmi2msg_time_tolerance(stop));
    snprintf(out, n, FMI2MSG_PAST_STOP_TIME, a, b, tol);
    return 1;
}

/* Is `guid`, as a host gave it to fmi2Instantiate (NULL too), not the FMU's `own`? Then 1 and FMI2MSG_GUID into
   out[n]. A host that mixes up two FMUs (or the two kinds of one) would otherwise run a model whose
   variables are not the ones its modelDescription.xml told it of. */
static inline int fmi2msg_guid_problem(char *out, size_t n, const char *identifier, const char *guid,
                                       const char *own) {
    char given[1024];
    if (guid && strcmp(guid, own) == 0) return 0;
    if (guid)
        snprintf(given, sizeof given, "\"%s\"", guid);
    else
        snprintf(given, sizeof given, "NULL");
    snprintf(out, n, FMI2MSG_GUID, identifier, given, own);
    return 1;
}

/* Is `category` one of FMI2MSG_CATEGORIES? */
static inline int fmi2msg_known_category(const char *category) {
    static const char *const names[] = {"logStatusWarning", "logStatusDiscard", "logStatusError", "logStatusFatal",
                                        "logAll"};
    size_t k;
    if (!category) return 0;
    for (k = 0; k < sizeof names / sizeof names[0]; k++)
        if (strcmp(category, names[k]) == 0) return 1;
    return 0;
}

#endif
