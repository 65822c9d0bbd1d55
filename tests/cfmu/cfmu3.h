/* The contract between the shared FMI 3.0 layer (fmi3.c) and one model (models3/<Name>.c).
 *
 * The FMI 3.0 counterpart of cfmu.h. A model is (1) its State struct, (2) start values,
 * (3) a table of its variables -- type, number of elements (the product of its <Dimension>s,
 * 1 for a scalar), where it lives in the State and when it may be set -- (4) the outputs
 * computed from inputs and parameters (direct feedthrough) and (5) the co-simulation step.
 * fmi3.c implements every fmi3* function once over that descriptor: the state machine,
 * argument checks (a bad call returns fmi3Error with a log message, never crashes), get/set
 * of scalars and arrays of any type as row-major copies from/to the State, logging through
 * the host's callback, and FMU-state get/set/serialisation (the State is plain bytes, so a
 * snapshot is a copy of it). Value reference 0 is the independent variable `time`, served by
 * fmi3.c.
 */
#ifndef CFMU3_H
#define CFMU3_H

#include <stddef.h>

#include "fmi3Functions.h"

#define CFMU_CLOCKS_MAX 8

typedef enum {
    Instantiated = 1 << 0,
    InitializationMode = 1 << 1,
    StepMode = 1 << 2,
    Terminated = 1 << 3,
    EventMode = 1 << 4,
    ContinuousTimeMode = 1 << 5 /* Model Exchange */
} Phase;

typedef struct {
    char *name;
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
    fmi3Boolean logging;
    Phase phase;
    fmi3Float64 time;        /* the current communication point */
    fmi3Boolean terminated;  /* the model asked to end the simulation (terminateSimulation) */
    void *state;             /* the model's State struct */
    /* as instantiated (a model without an update hook has no event mode: both stay false) */
    fmi3Boolean event_mode_used, early_return_allowed;
    /* set by the model's step: it needs Event Mode (eventHandlingNeeded) and, returning early
     * (only when allowed), the time it stopped at (fmi3.c presets t + h) */
    fmi3Boolean event_needed;
    fmi3Float64 stopped_at;
    fmi3Boolean me;             /* a Model Exchange instance */
    fmi3Boolean states_changed; /* set by the update hook: valuesOfContinuousStatesChanged */
    /* whether each of the model's clocks (Model.clocks, same order) is active now */
    fmi3Clock clock_active[CFMU_CLOCKS_MAX];
} Instance;

/* The FMI 3.0 types, in the order of their element sizes table in fmi3.c. A String lives in
 * the State as char[CFMU_STRING_MAX] (NUL-terminated), a Binary as a CfmuBinary: fixed-size
 * storage, so the State stays plain bytes and a snapshot is still a copy of it. */
typedef enum {
    TFloat32, TFloat64, TInt8, TUInt8, TInt16, TUInt16, TInt32, TUInt32, TInt64, TUInt64, TBoolean,
    TString, TBinary
} VarType;

#define CFMU_STRING_MAX 256
#define CFMU_BINARY_MAX 64
typedef struct {
    size_t size;
    fmi3Byte data[CFMU_BINARY_MAX];
} CfmuBinary;

/* When fmi3Set* may change a variable (FMI 3.0, 2.3.3): parameters and exact start values
 * only before fmi3ExitInitializationMode, inputs always. */
typedef enum { SetNever = 0, SetInit, SetAlways } Settable;

typedef struct {
    fmi3ValueReference vr;
    VarType type;
    size_t size;   /* number of elements, row-major (the largest, for an array Model.size sizes) */
    size_t offset; /* offsetof(State, field) */
    Settable settable;
} Variable;

/* A Clock variable (FMI 3.0 2.2.8): an input clock is activated by the importer with
 * fmi3SetClock in Event Mode, which runs the model's tick hook (its clocked partition) at
 * once; an output clock is activated by the model (in the tick hook) and reads active from
 * fmi3GetClock once, then inactive. fmi3UpdateDiscreteStates deactivates every clock.
 * interval > 0: a periodic clock with that constant interval and shift (served by
 * fmi3GetIntervalDecimal / fmi3GetShiftDecimal); interval 0: a triggered clock. */
typedef struct {
    fmi3ValueReference vr;
    fmi3Boolean output;
    fmi3Float64 interval, shift;
} Clock;

typedef struct {
    const char *token; /* instantiationToken */
    size_t state_size;
    const Variable *variables;
    size_t n_variables;

    void (*start)(void *s); /* start values */
    /* NULL, or why the parameters are unusable (checked at fmi3ExitInitializationMode). */
    const char *(*invalid)(const void *s);
    /* NULL, or compute the outputs that depend directly on inputs and parameters; called
     * after every successful fmi3Set*, fmi3ExitInitializationMode and fmi3DoStep. */
    void (*outputs)(void *s);
    /* Advance the state from communication point t by h > 0. Returns fmi3OK (setting
     * c->terminated to ask for the end of the simulation) or fmi3Error after a log line. */
    fmi3Status (*step)(Instance *c, fmi3Float64 t, fmi3Float64 h);
    /* NULL (hasEventMode false), or the discrete-state update of Event Mode at c->time
     * (fmi3UpdateDiscreteStates): sets whether another update is needed and the next time
     * event. */
    void (*update)(Instance *c, fmi3Boolean *again, fmi3Boolean *nextEventTimeDefined, fmi3Float64 *nextEventTime);
    /* NULL (every variable has its fixed size), or the number of elements of v now: an array
     * sized by a structural parameter has the parameter's value (its storage in the State is
     * for the largest size allowed). */
    size_t (*size)(const void *s, const Variable *v);
    /* Model Exchange (nx > 0 or nz > 0 with model_exchange): the continuous states x, their
     * derivatives at c->time and the event indicators z; Event Mode is the update hook (NULL:
     * no discrete states), which sets c->states_changed after re-initialising x. */
    fmi3Boolean model_exchange;
    size_t nx, nz;
    void (*get_x)(const void *s, fmi3Float64 x[]);
    void (*set_x)(void *s, const fmi3Float64 x[]);
    void (*get_dx)(const void *s, fmi3Float64 t, fmi3Float64 dx[]);
    void (*get_z)(const void *s, fmi3Float64 t, fmi3Float64 z[]);
    /* Clocks (at most CFMU_CLOCKS_MAX; needs the update hook: Event Mode) and the clocked
     * partition of input clock `k` (its index in clocks), run when fmi3SetClock activates it:
     * it may activate output clocks by setting c->clock_active[j]. */
    const Clock *clocks;
    size_t n_clocks;
    void (*tick)(Instance *c, size_t k);
} Model;

extern const Model MODEL;

/* Log through the host's callback. Messages at fmi3OK are sent only while debug logging is
 * on; warnings and errors always. The text must not contain '%'. */
void cfmu_log(const Instance *c, fmi3Status status, const char *category, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));

#endif
