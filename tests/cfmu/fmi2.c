/* Every FMI 2.0 function, once, over the Model descriptor of cfmu.h (compiled with one
 * models/<Name>.c into <Name>.so). */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "cfmu.h"

#define LOG_CATEGORIES_N 2
static const char *const LOG_CATEGORIES[LOG_CATEGORIES_N] = {"logEvents", "logStatusError"};

#define ANY_PHASE                                                                               \
    (Instantiated | InitializationMode | StepMode | StepFailed | EventMode | ContinuousTimeMode | \
     Terminated)
#define GETTABLE (InitializationMode | StepMode | StepFailed | EventMode | ContinuousTimeMode | Terminated)
#define SETTABLE (Instantiated | InitializationMode | StepMode | EventMode | ContinuousTimeMode)

static const char *phase_name(Phase p) {
    switch (p) {
    case Instantiated: return "Instantiated";
    case InitializationMode: return "Initialization Mode";
    case StepMode: return "Step Mode";
    case StepFailed: return "Step Failed (after fmi2Discard)";
    case EventMode: return "Event Mode";
    case ContinuousTimeMode: return "Continuous-Time Mode";
    case Terminated: return "Terminated";
    }
    return "?";
}

void cfmu_log(const Instance *c, fmi2Status status, const char *category, const char *fmt, ...) {
    if (!c || !c->cb.logger || (status == fmi2OK && !c->logging)) return;
    char buf[512];
    va_list args;
    va_start(args, fmt);
    vsnprintf(buf, sizeof buf, fmt, args);
    va_end(args);
    c->cb.logger(c->cb.componentEnvironment, c->name, status, category, buf);
}

/* The one gate of every call on an instance: NULL, wrong interface or wrong phase -> fmi2Error. */
static int allowed(const Instance *c, const char *fn, unsigned phases, int interface) {
    if (!c) return 0; /* nobody to log to */
    if (interface >= 0 && (int)c->type != interface) {
        cfmu_log(c, fmi2Error, "logStatusError", "%s: not available in a %s instance", fn,
                 c->type == fmi2CoSimulation ? "Co-Simulation" : "Model Exchange");
        return 0;
    }
    if (!(c->phase & phases)) {
        cfmu_log(c, fmi2Error, "logStatusError", "%s: not allowed in %s", fn, phase_name(c->phase));
        return 0;
    }
    return 1;
}

#define CHECK(fn, phases, interface)                                                            \
    Instance *inst = (Instance *)c;                                                             \
    if (!allowed(inst, fn, phases, interface)) return fmi2Error

static fmi2Status fail(const Instance *c, const char *fn, const char *what) {
    cfmu_log(c, fmi2Error, "logStatusError", "%s: %s", fn, what);
    return fmi2Error;
}

static fmi2Status var_fail(const Instance *c, const char *fn, fmi2ValueReference vr, VarStatus st) {
    static const char *const why[] = {"", "unknown value reference", "not settable now", "value out of range", "string too long or NULL"};
    cfmu_log(c, fmi2Error, "logStatusError", "%s: variable with value reference %u: %s", fn, vr, why[st]);
    return fmi2Error;
}

/* ---------------------------------------------------------------- common functions */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    CHECK("fmi2SetDebugLogging", ANY_PHASE, -1);
    if (nCategories > 0 && !categories) return fail(inst, "fmi2SetDebugLogging", "categories is NULL");
    for (size_t i = 0; i < nCategories; i++) {
        size_t k = 0;
        while (k < LOG_CATEGORIES_N && (!categories[i] || strcmp(categories[i], LOG_CATEGORIES[k])))
            k++;
        if (k == LOG_CATEGORIES_N) {
            cfmu_log(inst, fmi2Error, "logStatusError", "fmi2SetDebugLogging: unknown log category '%s'",
                     categories[i] ? categories[i] : "(null)");
            return fmi2Error;
        }
    }
    inst->logging = loggingOn;
    return fmi2OK;
}

static int live; /* instances of this loaded library not yet freed */

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    (void)fmuResourceLocation, (void)visible;
    if (!functions || !functions->allocateMemory || !functions->freeMemory) return NULL;
    /* a stack instance only to log the refusals below */
    Instance probe = {.name = (char *)(instanceName ? instanceName : "?"), .cb = *functions, .logging = 1};
    if (!instanceName || !*instanceName) {
        cfmu_log(&probe, fmi2Error, "logStatusError", "fmi2Instantiate: instanceName is empty");
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, MODEL.guid)) {
        cfmu_log(&probe, fmi2Error, "logStatusError", "fmi2Instantiate: GUID '%s' is not this FMU's '%s'",
                 fmuGUID ? fmuGUID : "(null)", MODEL.guid);
        return NULL;
    }
    if (fmuType == fmi2ModelExchange ? !MODEL.model_exchange : fmuType != fmi2CoSimulation || !MODEL.step) {
        cfmu_log(&probe, fmi2Error, "logStatusError", "fmi2Instantiate: this FMU offers no %s",
                 fmuType == fmi2ModelExchange ? "Model Exchange" : fmuType == fmi2CoSimulation ? "Co-Simulation" : "such interface");
        return NULL;
    }
    if (MODEL.once && live > 0) {
        cfmu_log(&probe, fmi2Error, "logStatusError",
                 "fmi2Instantiate: canBeInstantiatedOnlyOncePerProcess, and an instance is alive in this process");
        return NULL;
    }
    Instance *inst = functions->allocateMemory(1, sizeof(Instance));
    if (!inst) return NULL;
    inst->cb = *functions;
    inst->name = functions->allocateMemory(strlen(instanceName) + 1, 1);
    inst->state = functions->allocateMemory(1, MODEL.state_size);
    if (!inst->name || !inst->state) {
        functions->freeMemory(inst->name);
        functions->freeMemory(inst->state);
        functions->freeMemory(inst);
        return NULL;
    }
    strcpy(inst->name, instanceName);
    inst->type = fmuType;
    inst->logging = loggingOn;
    inst->phase = Instantiated;
    MODEL.start(inst->state);
    live++;
    cfmu_log(inst, fmi2OK, "logEvents", "fmi2Instantiate: %s instance",
             fmuType == fmi2CoSimulation ? "Co-Simulation" : "Model Exchange");
    return inst;
}

void fmi2FreeInstance(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (!inst) return;
    live--;
    inst->cb.freeMemory(inst->state);
    inst->cb.freeMemory(inst->name);
    inst->cb.freeMemory(inst);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)toleranceDefined, (void)tolerance;
    CHECK("fmi2SetupExperiment", Instantiated, -1);
    if (!isfinite(startTime)) return fail(inst, "fmi2SetupExperiment", "startTime is not finite");
    if (stopTimeDefined && !(stopTime >= startTime))
        return fail(inst, "fmi2SetupExperiment", "stopTime is before startTime");
    inst->time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    CHECK("fmi2EnterInitializationMode", Instantiated, -1);
    inst->phase = InitializationMode;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    CHECK("fmi2ExitInitializationMode", InitializationMode, -1);
    inst->phase = inst->type == fmi2CoSimulation ? StepMode : EventMode;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    CHECK("fmi2Terminate", StepMode | StepFailed | EventMode | ContinuousTimeMode, -1);
    inst->phase = Terminated;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    CHECK("fmi2Reset", ANY_PHASE, -1);
    MODEL.start(inst->state);
    inst->phase = Instantiated;
    inst->time = 0;
    inst->terminated = fmi2False;
    return fmi2OK;
}

/* Get/set by value reference: one loop per type over the model's hook. */
#define GETTER(Type, ctype, hook)                                                               \
    fmi2Status fmi2Get##Type(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,        \
                             ctype value[]) {                                                   \
        CHECK("fmi2Get" #Type, GETTABLE, -1);                                                   \
        if (nvr > 0 && (!vr || !value)) return fail(inst, "fmi2Get" #Type, "vr or value is NULL"); \
        for (size_t i = 0; i < nvr; i++) {                                                      \
            VarStatus st = MODEL.hook ? MODEL.hook(inst->state, vr[i], &value[i]) : VarUnknown; \
            if (st != VarOK) return var_fail(inst, "fmi2Get" #Type, vr[i], st);                \
        }                                                                                       \
        return fmi2OK;                                                                          \
    }

#define SETTER(Type, ctype, hook)                                                               \
    fmi2Status fmi2Set##Type(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,        \
                             const ctype value[]) {                                             \
        CHECK("fmi2Set" #Type, SETTABLE, -1);                                                   \
        if (nvr > 0 && (!vr || !value)) return fail(inst, "fmi2Set" #Type, "vr or value is NULL"); \
        int initializing = (inst->phase & (Instantiated | InitializationMode)) != 0;            \
        for (size_t i = 0; i < nvr; i++) {                                                      \
            VarStatus st = MODEL.hook ? MODEL.hook(inst->state, vr[i], value[i], initializing)  \
                                      : VarUnknown;                                             \
            if (st != VarOK) return var_fail(inst, "fmi2Set" #Type, vr[i], st);                \
        }                                                                                       \
        return fmi2OK;                                                                          \
    }

GETTER(Real, fmi2Real, get_real)
GETTER(Integer, fmi2Integer, get_integer)
GETTER(Boolean, fmi2Boolean, get_boolean)
GETTER(String, fmi2String, get_string)
SETTER(Real, fmi2Real, set_real)
SETTER(Integer, fmi2Integer, set_integer)
SETTER(Boolean, fmi2Boolean, set_boolean)
SETTER(String, fmi2String, set_string)

/* ---------------------------------------------------------------- FMU state */

#define SNAPSHOT_MAGIC 0x46554d53u /* "SMUF" */

typedef struct {
    unsigned magic;
    size_t state_size;
    Phase phase;
    fmi2Real time;
    fmi2Boolean terminated;
    unsigned char state[]; /* the model's State, copied with memcpy only */
} Snapshot;

static size_t snapshot_size(void) { return sizeof(Snapshot) + MODEL.state_size; }

static int is_snapshot(const Snapshot *s) {
    return s && s->magic == SNAPSHOT_MAGIC && s->state_size == MODEL.state_size;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    CHECK("fmi2GetFMUstate", ANY_PHASE, -1);
    if (!FMUstate) return fail(inst, "fmi2GetFMUstate", "FMUstate is NULL");
    Snapshot *s = *FMUstate; /* non-NULL: a snapshot of ours to overwrite */
    if (s && !is_snapshot(s)) return fail(inst, "fmi2GetFMUstate", "*FMUstate is not an FMU state of this FMU");
    if (!s && !(s = inst->cb.allocateMemory(1, snapshot_size())))
        return fail(inst, "fmi2GetFMUstate", "out of memory");
    s->magic = SNAPSHOT_MAGIC;
    s->state_size = MODEL.state_size;
    s->phase = inst->phase;
    s->time = inst->time;
    s->terminated = inst->terminated;
    memcpy(s->state, inst->state, MODEL.state_size);
    *FMUstate = s;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    CHECK("fmi2SetFMUstate", ANY_PHASE, -1);
    const Snapshot *s = FMUstate;
    if (!is_snapshot(s)) return fail(inst, "fmi2SetFMUstate", "not an FMU state of this FMU");
    inst->phase = s->phase;
    inst->time = s->time;
    inst->terminated = s->terminated;
    memcpy(inst->state, s->state, MODEL.state_size);
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    CHECK("fmi2FreeFMUstate", ANY_PHASE, -1);
    if (!FMUstate) return fail(inst, "fmi2FreeFMUstate", "FMUstate is NULL");
    inst->cb.freeMemory(*FMUstate);
    *FMUstate = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    CHECK("fmi2SerializedFMUstateSize", ANY_PHASE, -1);
    if (!is_snapshot(FMUstate) || !size)
        return fail(inst, "fmi2SerializedFMUstateSize", "not an FMU state of this FMU, or size is NULL");
    *size = snapshot_size();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[],
                                 size_t size) {
    CHECK("fmi2SerializeFMUstate", ANY_PHASE, -1);
    if (!is_snapshot(FMUstate) || !serializedState)
        return fail(inst, "fmi2SerializeFMUstate", "not an FMU state of this FMU, or buffer is NULL");
    if (size < snapshot_size()) return fail(inst, "fmi2SerializeFMUstate", "buffer too small");
    memcpy(serializedState, FMUstate, snapshot_size());
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate) {
    CHECK("fmi2DeSerializeFMUstate", ANY_PHASE, -1);
    if (!serializedState || !FMUstate) return fail(inst, "fmi2DeSerializeFMUstate", "NULL argument");
    Snapshot header;
    if (size != snapshot_size()) return fail(inst, "fmi2DeSerializeFMUstate", "wrong size");
    memcpy(&header, serializedState, sizeof header);
    if (!is_snapshot(&header)) return fail(inst, "fmi2DeSerializeFMUstate", "not a state of this FMU");
    Snapshot *s = inst->cb.allocateMemory(1, size);
    if (!s) return fail(inst, "fmi2DeSerializeFMUstate", "out of memory");
    memcpy(s, serializedState, size);
    *FMUstate = s;
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    (void)vUnknown_ref, (void)nUnknown, (void)vKnown_ref, (void)nKnown, (void)dvKnown, (void)dvUnknown;
    CHECK("fmi2GetDirectionalDerivative", ANY_PHASE, -1);
    return fail(inst, "fmi2GetDirectionalDerivative", "providesDirectionalDerivative is false");
}

/* ---------------------------------------------------------------- Model Exchange */

fmi2Status fmi2EnterEventMode(fmi2Component c) {
    CHECK("fmi2EnterEventMode", EventMode | ContinuousTimeMode, fmi2ModelExchange);
    inst->phase = EventMode;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    CHECK("fmi2NewDiscreteStates", EventMode, fmi2ModelExchange);
    if (!info) return fail(inst, "fmi2NewDiscreteStates", "fmi2EventInfo is NULL");
    *info = (fmi2EventInfo){fmi2False, fmi2False, fmi2False, fmi2False, fmi2False, 0.0};
    if (MODEL.event) MODEL.event(inst, info);
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    CHECK("fmi2EnterContinuousTimeMode", EventMode, fmi2ModelExchange);
    inst->phase = ContinuousTimeMode;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK("fmi2CompletedIntegratorStep", ContinuousTimeMode, fmi2ModelExchange);
    if (!enterEventMode || !terminateSimulation) return fail(inst, "fmi2CompletedIntegratorStep", "NULL argument");
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    if (MODEL.completed_step) MODEL.completed_step(inst, enterEventMode, terminateSimulation);
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    CHECK("fmi2SetTime", EventMode | ContinuousTimeMode, fmi2ModelExchange);
    if (!isfinite(time)) return fail(inst, "fmi2SetTime", "time is not finite");
    inst->time = time;
    return fmi2OK;
}

static fmi2Status check_nx(const Instance *c, const char *fn, const void *array, size_t nx) {
    if (!array) return fail(c, fn, "array is NULL");
    if (nx != MODEL.nx) {
        cfmu_log(c, fmi2Error, "logStatusError", "%s: nx is %zu, this FMU has %zu states", fn, nx, MODEL.nx);
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    CHECK("fmi2SetContinuousStates", ContinuousTimeMode, fmi2ModelExchange);
    if (check_nx(inst, "fmi2SetContinuousStates", x, nx) != fmi2OK) return fmi2Error;
    MODEL.set_x(inst->state, x);
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx) {
    CHECK("fmi2GetDerivatives", GETTABLE, fmi2ModelExchange);
    if (check_nx(inst, "fmi2GetDerivatives", derivatives, nx) != fmi2OK) return fmi2Error;
    MODEL.get_dx(inst->state, inst->time, derivatives);
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni) {
    CHECK("fmi2GetEventIndicators", GETTABLE, fmi2ModelExchange);
    if (ni != MODEL.nz) {
        cfmu_log(inst, fmi2Error, "logStatusError", "fmi2GetEventIndicators: ni is %zu, this FMU has %zu", ni, MODEL.nz);
        return fmi2Error;
    }
    if (ni == 0) return fmi2OK;
    if (!eventIndicators) return fail(inst, "fmi2GetEventIndicators", "array is NULL");
    MODEL.get_z(inst->state, inst->time, eventIndicators);
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    CHECK("fmi2GetContinuousStates", GETTABLE, fmi2ModelExchange);
    if (check_nx(inst, "fmi2GetContinuousStates", x, nx) != fmi2OK) return fmi2Error;
    MODEL.get_x(inst->state, x);
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    CHECK("fmi2GetNominalsOfContinuousStates", ANY_PHASE, fmi2ModelExchange);
    if (check_nx(inst, "fmi2GetNominalsOfContinuousStates", x_nominal, nx) != fmi2OK) return fmi2Error;
    for (size_t i = 0; i < nx; i++) x_nominal[i] = 1.0;
    return fmi2OK;
}

/* ---------------------------------------------------------------- Co-Simulation */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr, (void)nvr, (void)order, (void)value;
    CHECK("fmi2SetRealInputDerivatives", ANY_PHASE, fmi2CoSimulation);
    return fail(inst, "fmi2SetRealInputDerivatives", "canInterpolateInputs is false");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr, (void)nvr, (void)order, (void)value;
    CHECK("fmi2GetRealOutputDerivatives", ANY_PHASE, fmi2CoSimulation);
    return fail(inst, "fmi2GetRealOutputDerivatives", "maxOutputDerivativeOrder is 0");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK("fmi2DoStep", StepMode, fmi2CoSimulation);
    if (!isfinite(currentCommunicationPoint) || !(communicationStepSize > 0) || !isfinite(communicationStepSize))
        return fail(inst, "fmi2DoStep", "needs a finite currentCommunicationPoint and communicationStepSize > 0");
    inst->time = currentCommunicationPoint; /* a model that discards part of the step moves it on */
    fmi2Status status = MODEL.step(inst, currentCommunicationPoint, communicationStepSize);
    if (status == fmi2OK) {
        inst->time = currentCommunicationPoint + communicationStepSize;
    } else if (status == fmi2Discard) {
        inst->phase = StepFailed; /* inst->time is the last successful time */
    }
    return status;
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    CHECK("fmi2CancelStep", ANY_PHASE, fmi2CoSimulation);
    return fail(inst, "fmi2CancelStep", "fmi2DoStep is synchronous; there is no step to cancel");
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s, (void)value;
    CHECK("fmi2GetStatus", ANY_PHASE, fmi2CoSimulation);
    return fail(inst, "fmi2GetStatus", "fmi2DoStep is synchronous; no status is pending");
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    CHECK("fmi2GetRealStatus", StepMode | StepFailed | Terminated, fmi2CoSimulation);
    if (s != fmi2LastSuccessfulTime || !value)
        return fail(inst, "fmi2GetRealStatus", "only fmi2LastSuccessfulTime is available");
    *value = inst->time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s, (void)value;
    CHECK("fmi2GetIntegerStatus", ANY_PHASE, fmi2CoSimulation);
    return fail(inst, "fmi2GetIntegerStatus", "no Integer status is defined");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    CHECK("fmi2GetBooleanStatus", StepMode | StepFailed | Terminated, fmi2CoSimulation);
    if (s != fmi2Terminated || !value) return fail(inst, "fmi2GetBooleanStatus", "only fmi2Terminated is available");
    *value = inst->terminated;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s, (void)value;
    CHECK("fmi2GetStringStatus", ANY_PHASE, fmi2CoSimulation);
    return fail(inst, "fmi2GetStringStatus", "fmi2DoStep is synchronous; no status is pending");
}
