/* The contract between the shared FMI 2.0 layer (fmi2.c) and one model (models/<Name>.c).
 *
 * Modelled on the FMI standard's Reference-FMUs: each model file has the same few parts —
 * (1) value references and its State struct, (2) start values, (3) get/set by value
 * reference per type, (4) the co-simulation step (and, for Model Exchange, the continuous
 * states and derivatives) — and fills in one `Model` descriptor. fmi2.c implements every
 * fmi2* function once over that descriptor: the state machine, argument checks (bad calls
 * return fmi2Error with a log message, never crash), logging through the host's callback,
 * and FMU-state get/set/serialisation (the State struct is plain bytes, so a snapshot is a
 * copy of it).
 */
#ifndef CFMU_H
#define CFMU_H

#include <stddef.h>

#include "fmi2Functions.h"

typedef enum {
    Instantiated = 1 << 0,
    InitializationMode = 1 << 1,
    StepMode = 1 << 2,           /* CS: between doSteps */
    StepFailed = 1 << 3,         /* CS: doStep returned fmi2Discard */
    EventMode = 1 << 4,          /* ME */
    ContinuousTimeMode = 1 << 5, /* ME */
    Terminated = 1 << 6
} Phase;

typedef struct {
    char *name;
    fmi2Type type;
    fmi2CallbackFunctions cb;
    fmi2Boolean logging;
    Phase phase;
    fmi2Real time;          /* the current communication point (CS) or fmi2SetTime (ME) */
    fmi2Boolean terminated; /* the model asked to end the simulation (CS: with fmi2Discard) */
    void *state;            /* the model's State struct */
} Instance;

/* Result of a model's get/set hook. */
typedef enum { VarOK = 0, VarUnknown, VarNotSettable, VarOutOfRange, VarTooLong } VarStatus;

typedef struct {
    const char *guid;
    size_t state_size;
    fmi2Boolean model_exchange; /* offers Model Exchange as well as Co-Simulation */
    size_t nx;                  /* number of continuous states (Model Exchange) */
    fmi2Boolean once;           /* canBeInstantiatedOnlyOncePerProcess: one live instance per
                                   loaded library, as embedded code with static state allows */

    void (*start)(void *s); /* start values */

    /* `initializing` is true before fmi2ExitInitializationMode: only then may parameters and
     * exact start values be set. NULL hook: the model has no variable of that type. */
    VarStatus (*get_real)(const void *s, fmi2ValueReference vr, fmi2Real *value);
    VarStatus (*set_real)(void *s, fmi2ValueReference vr, fmi2Real value, int initializing);
    VarStatus (*get_integer)(const void *s, fmi2ValueReference vr, fmi2Integer *value);
    VarStatus (*set_integer)(void *s, fmi2ValueReference vr, fmi2Integer value, int initializing);
    VarStatus (*get_boolean)(const void *s, fmi2ValueReference vr, fmi2Boolean *value);
    VarStatus (*set_boolean)(void *s, fmi2ValueReference vr, fmi2Boolean value, int initializing);
    VarStatus (*get_string)(const void *s, fmi2ValueReference vr, fmi2String *value);
    VarStatus (*set_string)(void *s, fmi2ValueReference vr, fmi2String value, int initializing);

    /* Co-Simulation: advance the state from communication point t by h > 0. Returns fmi2OK,
     * or fmi2Discard after setting c->terminated to end the simulation at c->time (t unless
     * the model got further: fmi2GetRealStatus(fmi2LastSuccessfulTime) reports it). */
    fmi2Status (*step)(Instance *c, fmi2Real t, fmi2Real h);

    /* Model Exchange (nx > 0): states x and their derivatives dx/dt at c->time. */
    void (*get_x)(const void *s, fmi2Real x[]);
    void (*set_x)(void *s, const fmi2Real x[]);
    void (*get_dx)(const void *s, fmi2Real t, fmi2Real dx[]);
    /* Model Exchange events (NULL: none). nz event indicators z at c->time; `event` is
     * fmi2NewDiscreteStates (info zeroed before: set nextEventTime, valuesOfContinuousStatesChanged,
     * terminateSimulation ...); `completed_step` is fmi2CompletedIntegratorStep (both flags false
     * before). */
    size_t nz;
    void (*get_z)(const void *s, fmi2Real t, fmi2Real z[]);
    void (*event)(Instance *c, fmi2EventInfo *info);
    void (*completed_step)(Instance *c, fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation);
} Model;

extern const Model MODEL;

/* Log through the host's logger. Messages at fmi2OK are sent only while debug logging is on;
 * warnings, discards and errors always. The text must not contain '%' (hosts treat it as a
 * format string). */
void cfmu_log(const Instance *c, fmi2Status status, const char *category, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));

#endif
