/*
 * The interface of one native FMU as the FMI layers read it: its identity, variables, rules, outputs' ranges,
 * Model Exchange states and default parameters. The build generates each FMU's airsusp_interface.c, which
 * defines airsusp_this_fmu, from the same Python metadata as its modelDescription.xml; the FMI layers
 * (fmi2_cs.c, fmi3_cs.c) know no FMU of their own, so one compiled layer serves every FMU.
 */
#ifndef AIRSUSP_INTERFACE_H
#define AIRSUSP_INTERFACE_H
#include <stddef.h>

#include "fmi2TypesPlatform.h"
#include "airsusp_model.h"

typedef enum { VAR_REAL, VAR_INTEGER, VAR_BOOLEAN } var_type;
/* a continuous state that is no output, and a state's derivative: local variables of Model Exchange */
typedef enum {
    CAUSALITY_PARAMETER, CAUSALITY_INPUT, CAUSALITY_OUTPUT, CAUSALITY_STATE, CAUSALITY_DERIVATIVE
} var_causality;

/* One FMU variable, indexed by its value reference. */
typedef struct {
    const char *name;
    var_type type;
    var_causality causality;
    const char *unit;
    int rule;          /* index into AIRSUSP_RULE_TEXT, -1 for none */
    size_t offset;     /* parameters: offsetof(airsusp_params, name) */
    int index;         /* inputs: 0 value, 1 rate; outputs: output index; states, derivatives: state index */
    int in_design;     /* parameters: a field of the design (checked with it), else a common parameter */
} variable;

/* the most variables (value references) an FMU has: the instance's table by value reference has this room
   (the build refuses an FMU with more) */
#define AIRSUSP_MAX_VARIABLES 128

typedef struct {
    const char *model_identifier;
    const char *guid;
    int design;                                 /* AIRSUSP_BPR, ... */
    int kind;                                   /* AIRSUSP_QUARTER_CAR, ... */
    const char *const *rule_text;               /* by rule index */
    int (*rule_holds)(int rule, double v, const airsusp_params *p);
    const char *const *input_names;             /* the value and its rate */
    int n_output_names;
    const char *const *output_names;            /* by output index */
    const int *output_ranged;                   /* by output index: does it declare a range */
    const double *output_min, *output_max;
    const char *const *output_units;
    const char *const *output_range_text;       /* the range as a message states it */
    const char *excursion_format;               /* time, name, value, unit, range, reason */
    const char *reason_linearized, *reason_nonlinear;
    const char *vr_unknown;                     /* vr, last */
    const char *vr_type;                        /* vr, name, var_type, call_type */
    const char *vr_output;                      /* vr, name */
    int n_states, n_event_indicators, provides_jacobian;
    const char *const *event_indicator_names;   /* the event indicators' variables (FMI 3.0 declares them) */
    const fmi2ValueReference *state_vr;         /* by state: its value reference */
    const fmi2ValueReference *derivative_vr;    /* by state: its derivative's */
    int n_variables;
    const variable *variables;                  /* by value reference */
    void (*default_params)(airsusp_params *p);  /* the start values, and the design's other defaults */
} airsusp_interface;

extern const airsusp_interface airsusp_this_fmu;

#define AIRSUSP_MODEL_IDENTIFIER (airsusp_this_fmu.model_identifier)
#define AIRSUSP_GUID (airsusp_this_fmu.guid)
#define AIRSUSP_DESIGN (airsusp_this_fmu.design)
#define AIRSUSP_KIND (airsusp_this_fmu.kind)
#define AIRSUSP_RULE_TEXT (airsusp_this_fmu.rule_text)
#define airsusp_rule_holds (*airsusp_this_fmu.rule_holds)
#define AIRSUSP_INPUT_NAMES (airsusp_this_fmu.input_names)
#define AIRSUSP_N_OUTPUT_NAMES (airsusp_this_fmu.n_output_names)
#define AIRSUSP_OUTPUT_NAMES (airsusp_this_fmu.output_names)
#define AIRSUSP_OUTPUT_RANGED (airsusp_this_fmu.output_ranged)
#define AIRSUSP_OUTPUT_MIN (airsusp_this_fmu.output_min)
#define AIRSUSP_OUTPUT_MAX (airsusp_this_fmu.output_max)
#define AIRSUSP_OUTPUT_UNITS (airsusp_this_fmu.output_units)
#define AIRSUSP_OUTPUT_RANGE_TEXT (airsusp_this_fmu.output_range_text)
#define AIRSUSP_EXCURSION_FORMAT (airsusp_this_fmu.excursion_format)
#define AIRSUSP_REASON_LINEARIZED (airsusp_this_fmu.reason_linearized)
#define AIRSUSP_REASON_NONLINEAR (airsusp_this_fmu.reason_nonlinear)
#define AIRSUSP_VR_UNKNOWN (airsusp_this_fmu.vr_unknown)
#define AIRSUSP_VR_TYPE (airsusp_this_fmu.vr_type)
#define AIRSUSP_VR_OUTPUT (airsusp_this_fmu.vr_output)
#define AIRSUSP_N_STATES (airsusp_this_fmu.n_states)
#define AIRSUSP_N_EVENT_INDICATORS (airsusp_this_fmu.n_event_indicators)
#define AIRSUSP_PROVIDES_JACOBIAN (airsusp_this_fmu.provides_jacobian)
#define AIRSUSP_EVENT_INDICATOR_NAMES (airsusp_this_fmu.event_indicator_names)
#define AIRSUSP_STATE_VR (airsusp_this_fmu.state_vr)
#define AIRSUSP_DERIVATIVE_VR (airsusp_this_fmu.derivative_vr)
#define AIRSUSP_N_VARIABLES (airsusp_this_fmu.n_variables)
#define AIRSUSP_VARIABLES (airsusp_this_fmu.variables)
/* is vr a value reference of the FMU's FMI 2.0 variables */
#define AIRSUSP_IS_VR(vr) ((vr) < (fmi2ValueReference)airsusp_this_fmu.n_variables)
#define airsusp_default_params (*airsusp_this_fmu.default_params)

#endif
