/* Every function of fmi3Functions.h, once, over the Model descriptor of cfmu3.h (compiled
 * with one models3/<Name>.c into <Name>.so). Co-Simulation, with Event Mode and early return
 * for a model that has an update hook, and clocks for a model with a Clock table: Model
 * Exchange, Scheduled Execution, clock fractions and interval/shift setters, configuration
 * mode, derivatives and per-element dependencies are exported but refused with fmi3Error and
 * a log line. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cfmu3.h"

#define LOG_CATEGORIES_N 2
static const char *const LOG_CATEGORIES[LOG_CATEGORIES_N] = {"logEvents", "logStatusError"};

static const size_t ELEMENT_SIZE[] = {
    sizeof(fmi3Float32), sizeof(fmi3Float64), sizeof(fmi3Int8),   sizeof(fmi3UInt8),
    sizeof(fmi3Int16),   sizeof(fmi3UInt16),  sizeof(fmi3Int32),  sizeof(fmi3UInt32),
    sizeof(fmi3Int64),   sizeof(fmi3UInt64),  sizeof(fmi3Boolean), CFMU_STRING_MAX,
    sizeof(CfmuBinary)};

#define ANY_PHASE (Instantiated | InitializationMode | StepMode | Terminated | EventMode | ContinuousTimeMode)
#define GETTABLE (InitializationMode | StepMode | EventMode | Terminated | ContinuousTimeMode)
#define SETTABLE (Instantiated | InitializationMode | StepMode | EventMode | ContinuousTimeMode)

static const char *phase_name(Phase p) {
    switch (p) {
    case Instantiated: return "Instantiated";
    case InitializationMode: return "Initialization Mode";
    case StepMode: return "Step Mode";
    case Terminated: return "Terminated";
    case EventMode: return "Event Mode";
    case ContinuousTimeMode: return "Continuous-Time Mode";
    }
    return "?";
}

void cfmu_log(const Instance *c, fmi3Status status, const char *category, const char *fmt, ...) {
    if (!c || !c->log || (status == fmi3OK && !c->logging)) return;
    char buf[512];
    va_list args;
    va_start(args, fmt);
    vsnprintf(buf, sizeof buf, fmt, args);
    va_end(args);
    c->log(c->env, status, category, buf);
}

/* The one gate of every call on an instance: NULL or wrong phase -> fmi3Error. */
static int allowed(const Instance *c, const char *fn, unsigned phases) {
    if (!c) return 0; /* nobody to log to */
    if (!(c->phase & phases)) {
        cfmu_log(c, fmi3Error, "logStatusError", "%s: not allowed in %s", fn, phase_name(c->phase));
        return 0;
    }
    return 1;
}

#define CHECK(fn, phases)                                                                       \
    Instance *inst = (Instance *)instance;                                                      \
    if (!allowed(inst, fn, phases)) return fmi3Error

static fmi3Status fail(const Instance *c, const char *fn, const char *what) {
    cfmu_log(c, fmi3Error, "logStatusError", "%s: %s", fn, what);
    return fmi3Error;
}

/* A refused optional feature: the function exists, the capability flag says no. */
#define UNSUPPORTED(fn, why)                                                                    \
    CHECK(fn, ANY_PHASE);                                                                       \
    return fail(inst, fn, why)

/* ---------------------------------------------------------------- common functions */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    CHECK("fmi3SetDebugLogging", ANY_PHASE);
    if (nCategories > 0 && !categories) return fail(inst, "fmi3SetDebugLogging", "categories is NULL");
    for (size_t i = 0; i < nCategories; i++) {
        size_t k = 0;
        while (k < LOG_CATEGORIES_N && (!categories[i] || strcmp(categories[i], LOG_CATEGORIES[k])))
            k++;
        if (k == LOG_CATEGORIES_N) {
            cfmu_log(inst, fmi3Error, "logStatusError", "fmi3SetDebugLogging: unknown log category '%s'",
                     categories[i] ? categories[i] : "(null)");
            return fmi3Error;
        }
    }
    inst->logging = loggingOn;
    return fmi3OK;
}

static fmi3Instance instantiate(const char *fn, fmi3String instanceName, fmi3String instantiationToken,
                                fmi3Boolean loggingOn, fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                fmi3InstanceEnvironment instanceEnvironment, fmi3LogMessageCallback logMessage,
                                fmi3Boolean me) {
    /* a stack instance only to log the refusals below */
    Instance probe = {.name = (char *)(instanceName ? instanceName : "?"), .env = instanceEnvironment,
                      .log = logMessage, .logging = 1};
    if (!instanceName || !*instanceName) {
        cfmu_log(&probe, fmi3Error, "logStatusError", "%s: instanceName is empty", fn);
        return NULL;
    }
    if (!instantiationToken || strcmp(instantiationToken, MODEL.token)) {
        cfmu_log(&probe, fmi3Error, "logStatusError",
                 "%s: instantiationToken '%s' is not this FMU's '%s'", fn,
                 instantiationToken ? instantiationToken : "(null)", MODEL.token);
        return NULL;
    }
    Instance *inst = calloc(1, sizeof(Instance));
    if (!inst) return NULL;
    inst->name = malloc(strlen(instanceName) + 1);
    inst->state = calloc(1, MODEL.state_size);
    if (!inst->name || !inst->state) {
        free(inst->name);
        free(inst->state);
        free(inst);
        return NULL;
    }
    strcpy(inst->name, instanceName);
    inst->env = instanceEnvironment;
    inst->log = logMessage;
    inst->logging = loggingOn;
    inst->phase = Instantiated;
    inst->event_mode_used = MODEL.update && eventModeUsed;
    inst->early_return_allowed = MODEL.update && earlyReturnAllowed;
    inst->me = me;
    MODEL.start(inst->state);
    if (MODEL.outputs) MODEL.outputs(inst->state);
    cfmu_log(inst, fmi3OK, "logEvents", "%s: instance '%s'", fn, inst->name);
    return inst;
}

static fmi3Instance no_interface(fmi3String instanceName, fmi3InstanceEnvironment env, fmi3LogMessageCallback log,
                                 const char *fn, const char *offers);

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    /* providesIntermediateUpdate is false: intermediate variables have nothing to act on;
     * eventModeUsed and earlyReturnAllowed count only for a model with Event Mode */
    (void)resourcePath, (void)visible;
    (void)requiredIntermediateVariables, (void)nRequiredIntermediateVariables, (void)intermediateUpdate;
    if (!MODEL.step)
        return no_interface(instanceName, instanceEnvironment, logMessage, "fmi3InstantiateCoSimulation",
                            "Model Exchange only");
    return instantiate("fmi3InstantiateCoSimulation", instanceName, instantiationToken, loggingOn, eventModeUsed,
                       earlyReturnAllowed, instanceEnvironment, logMessage, fmi3False);
}

static fmi3Instance no_interface(fmi3String instanceName, fmi3InstanceEnvironment env, fmi3LogMessageCallback log,
                                 const char *fn, const char *offers) {
    Instance probe = {.name = (char *)(instanceName ? instanceName : "?"), .env = env, .log = log, .logging = 1};
    cfmu_log(&probe, fmi3Error, "logStatusError", "%s: this FMU offers %s", fn, offers);
    return NULL;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    (void)resourcePath, (void)visible;
    if (!MODEL.model_exchange)
        return no_interface(instanceName, instanceEnvironment, logMessage, "fmi3InstantiateModelExchange",
                            "Co-Simulation only");
    return instantiate("fmi3InstantiateModelExchange", instanceName, instantiationToken, loggingOn, fmi3True,
                       fmi3False, instanceEnvironment, logMessage, fmi3True);
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption) {
    (void)instantiationToken, (void)resourcePath, (void)visible, (void)loggingOn;
    (void)clockUpdate, (void)lockPreemption, (void)unlockPreemption;
    return no_interface(instanceName, instanceEnvironment, logMessage, "fmi3InstantiateScheduledExecution",
                        MODEL.model_exchange ? "no Scheduled Execution" : "Co-Simulation only");
}

void fmi3FreeInstance(fmi3Instance instance) {
    Instance *inst = (Instance *)instance;
    if (!inst) return;
    free(inst->state);
    free(inst->name);
    free(inst);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    (void)toleranceDefined, (void)tolerance;
    CHECK("fmi3EnterInitializationMode", Instantiated);
    if (!isfinite(startTime)) return fail(inst, "fmi3EnterInitializationMode", "startTime is not finite");
    if (stopTimeDefined && !(stopTime >= startTime))
        return fail(inst, "fmi3EnterInitializationMode", "stopTime is before startTime");
    inst->time = startTime;
    inst->phase = InitializationMode;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    CHECK("fmi3ExitInitializationMode", InitializationMode);
    const char *why = MODEL.invalid ? MODEL.invalid(inst->state) : NULL;
    if (why) return fail(inst, "fmi3ExitInitializationMode", why);
    if (MODEL.outputs) MODEL.outputs(inst->state);
    /* FMI 3.0 4.2.3: with eventModeUsed the FMU leaves initialization into Event Mode */
    inst->phase = inst->event_mode_used || inst->me ? EventMode : StepMode;
    return fmi3OK;
}

#define NO_EVENT_MODE "hasEventMode is false (or eventModeUsed was false)"

fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    CHECK("fmi3EnterEventMode", StepMode | ContinuousTimeMode);
    if (!inst->event_mode_used && !inst->me) return fail(inst, "fmi3EnterEventMode", NO_EVENT_MODE);
    inst->phase = EventMode;
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
    CHECK("fmi3Terminate", StepMode | EventMode | ContinuousTimeMode);
    inst->phase = Terminated;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    CHECK("fmi3Reset", ANY_PHASE);
    MODEL.start(inst->state);
    if (MODEL.outputs) MODEL.outputs(inst->state);
    inst->phase = Instantiated;
    inst->time = 0;
    inst->terminated = fmi3False;
    return fmi3OK;
}

/* ---------------------------------------------------------------- get/set */

static const Variable *find(fmi3ValueReference vr, VarType type) {
    for (size_t i = 0; i < MODEL.n_variables; i++)
        if (MODEL.variables[i].vr == vr && MODEL.variables[i].type == type) return &MODEL.variables[i];
    return NULL;
}

/* The number of elements of a variable now (an array sized by a structural parameter: its value). */
static size_t elements(const Instance *c, const Variable *v) {
    return MODEL.size ? MODEL.size(c->state, v) : v->size;
}

/* Resolve the value references of one call and check that their elements add up to nValues
 * (FMI 3.0: the values of all variables, arrays row-major, in one flat array). */
static int resolve(const Instance *c, const char *fn, VarType type, const fmi3ValueReference vr[], size_t nvr,
                   const void *values, size_t nValues) {
    if (nvr > 0 && (!vr || !values)) return fail(c, fn, "valueReferences or values is NULL"), 0;
    size_t n = 0;
    for (size_t i = 0; i < nvr; i++) {
        const Variable *v = find(vr[i], type);
        if (vr[i] == 0 && type == TFloat64) {
            n += 1; /* time */
        } else if (!v) {
            cfmu_log(c, fmi3Error, "logStatusError", "%s: no variable of this type has value reference %u", fn,
                     vr[i]);
            return 0;
        } else {
            n += elements(c, v);
        }
    }
    if (n != nValues) {
        cfmu_log(c, fmi3Error, "logStatusError", "%s: nValues is %zu, the variables have %zu elements", fn,
                 nValues, n);
        return 0;
    }
    return 1;
}

/* All or nothing: every variable of a set call is checked before anything is copied. */
static int settable(const Instance *c, const char *fn, VarType type, const fmi3ValueReference vr[], size_t nvr) {
    int initializing = (c->phase & (Instantiated | InitializationMode)) != 0;
    for (size_t i = 0; i < nvr; i++) {
        const Variable *v = find(vr[i], type);
        if (!v || v->settable == SetNever || (v->settable == SetInit && !initializing)) {
            cfmu_log(c, fmi3Error, "logStatusError", "%s: the variable with value reference %u cannot be set in %s",
                     fn, vr[i], phase_name(c->phase));
            return 0;
        }
    }
    return 1;
}

static fmi3Status get_values(fmi3Instance instance, const char *fn, VarType type, const fmi3ValueReference vr[],
                             size_t nvr, void *values, size_t nValues) {
    CHECK(fn, GETTABLE);
    if (!resolve(inst, fn, type, vr, nvr, values, nValues)) return fmi3Error;
    unsigned char *out = values;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] == 0 && type == TFloat64) {
            memcpy(out, &inst->time, sizeof inst->time);
            out += sizeof inst->time;
            continue;
        }
        const Variable *v = find(vr[i], type);
        size_t bytes = elements(inst, v) * ELEMENT_SIZE[type];
        memcpy(out, (const unsigned char *)inst->state + v->offset, bytes);
        out += bytes;
    }
    return fmi3OK;
}

static fmi3Status set_values(fmi3Instance instance, const char *fn, VarType type, const fmi3ValueReference vr[],
                             size_t nvr, const void *values, size_t nValues) {
    CHECK(fn, SETTABLE);
    if (!resolve(inst, fn, type, vr, nvr, values, nValues) || !settable(inst, fn, type, vr, nvr))
        return fmi3Error;
    const unsigned char *in = values;
    for (size_t i = 0; i < nvr; i++) {
        const Variable *v = find(vr[i], type);
        size_t bytes = elements(inst, v) * ELEMENT_SIZE[type];
        memcpy((unsigned char *)inst->state + v->offset, in, bytes);
        in += bytes;
    }
    if (MODEL.outputs) MODEL.outputs(inst->state);
    return fmi3OK;
}

#define GET_SET(Type, ctype)                                                                    \
    fmi3Status fmi3Get##Type(fmi3Instance instance, const fmi3ValueReference valueReferences[], \
                             size_t nValueReferences, ctype values[], size_t nValues) {         \
        return get_values(instance, "fmi3Get" #Type, T##Type, valueReferences, nValueReferences, \
                          values, nValues);                                                     \
    }                                                                                           \
    fmi3Status fmi3Set##Type(fmi3Instance instance, const fmi3ValueReference valueReferences[], \
                             size_t nValueReferences, const ctype values[], size_t nValues) {   \
        return set_values(instance, "fmi3Set" #Type, T##Type, valueReferences, nValueReferences, \
                          values, nValues);                                                     \
    }

GET_SET(Float32, fmi3Float32)
GET_SET(Float64, fmi3Float64)
GET_SET(Int8, fmi3Int8)
GET_SET(UInt8, fmi3UInt8)
GET_SET(Int16, fmi3Int16)
GET_SET(UInt16, fmi3UInt16)
GET_SET(Int32, fmi3Int32)
GET_SET(UInt32, fmi3UInt32)
GET_SET(Int64, fmi3Int64)
GET_SET(UInt64, fmi3UInt64)
GET_SET(Boolean, fmi3Boolean)

/* String and Binary: the host gets pointers into the State (valid until the next call on the
 * instance, FMI 3.0 2.2.6.1) and sets copies; a value longer than its storage is refused. */
static char *string_at(const Instance *c, const Variable *v, size_t k) {
    return (char *)c->state + v->offset + k * CFMU_STRING_MAX;
}

static CfmuBinary *binary_at(const Instance *c, const Variable *v, size_t k) {
    return (CfmuBinary *)((unsigned char *)c->state + v->offset) + k;
}

fmi3Status fmi3GetString(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         fmi3String values[], size_t nValues) {
    CHECK("fmi3GetString", GETTABLE);
    if (!resolve(inst, "fmi3GetString", TString, valueReferences, nValueReferences, values, nValues))
        return fmi3Error;
    size_t j = 0;
    for (size_t i = 0; i < nValueReferences; i++) {
        const Variable *v = find(valueReferences[i], TString);
        for (size_t k = 0; k < elements(inst, v); k++) values[j++] = string_at(inst, v, k);
    }
    return fmi3OK;
}

fmi3Status fmi3SetString(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         const fmi3String values[], size_t nValues) {
    CHECK("fmi3SetString", SETTABLE);
    if (!resolve(inst, "fmi3SetString", TString, valueReferences, nValueReferences, values, nValues) ||
        !settable(inst, "fmi3SetString", TString, valueReferences, nValueReferences))
        return fmi3Error;
    for (size_t j = 0; j < nValues; j++)
        if (!values[j] || strlen(values[j]) >= CFMU_STRING_MAX)
            return fail(inst, "fmi3SetString", "a value is NULL or longer than 255 bytes");
    size_t j = 0;
    for (size_t i = 0; i < nValueReferences; i++) {
        const Variable *v = find(valueReferences[i], TString);
        for (size_t k = 0; k < elements(inst, v); k++) strcpy(string_at(inst, v, k), values[j++]);
    }
    if (MODEL.outputs) MODEL.outputs(inst->state);
    return fmi3OK;
}

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues) {
    CHECK("fmi3GetBinary", GETTABLE);
    if (!resolve(inst, "fmi3GetBinary", TBinary, valueReferences, nValueReferences, values, nValues))
        return fmi3Error;
    if (nValues > 0 && !valueSizes) return fail(inst, "fmi3GetBinary", "valueSizes is NULL");
    size_t j = 0;
    for (size_t i = 0; i < nValueReferences; i++) {
        const Variable *v = find(valueReferences[i], TBinary);
        for (size_t k = 0; k < elements(inst, v); k++, j++) {
            valueSizes[j] = binary_at(inst, v, k)->size;
            values[j] = binary_at(inst, v, k)->data;
        }
    }
    return fmi3OK;
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         const size_t valueSizes[], const fmi3Binary values[], size_t nValues) {
    CHECK("fmi3SetBinary", SETTABLE);
    if (!resolve(inst, "fmi3SetBinary", TBinary, valueReferences, nValueReferences, values, nValues) ||
        !settable(inst, "fmi3SetBinary", TBinary, valueReferences, nValueReferences))
        return fmi3Error;
    if (nValues > 0 && !valueSizes) return fail(inst, "fmi3SetBinary", "valueSizes is NULL");
    for (size_t j = 0; j < nValues; j++)
        if (valueSizes[j] > CFMU_BINARY_MAX || (valueSizes[j] && !values[j]))
            return fail(inst, "fmi3SetBinary", "a value is NULL or longer than 64 bytes");
    size_t j = 0;
    for (size_t i = 0; i < nValueReferences; i++) {
        const Variable *v = find(valueReferences[i], TBinary);
        for (size_t k = 0; k < elements(inst, v); k++, j++) {
            CfmuBinary *b = binary_at(inst, v, k);
            b->size = valueSizes[j];
            if (b->size) memcpy(b->data, values[j], b->size);
        }
    }
    if (MODEL.outputs) MODEL.outputs(inst->state);
    return fmi3OK;
}

/* Clocks (FMI 3.0 2.2.8): a model without them has none, and only the empty calls succeed. */
static long clock_index(fmi3ValueReference vr) {
    for (size_t k = 0; k < MODEL.n_clocks; k++)
        if (MODEL.clocks[k].vr == vr) return (long)k;
    return -1;
}

static int clock_refs_ok(const Instance *c, const char *fn, const fmi3ValueReference vr[], size_t nvr,
                         const void *values) {
    if (nvr > 0 && (!vr || !values)) return fail(c, fn, "valueReferences or values is NULL"), 0;
    for (size_t i = 0; i < nvr; i++)
        if (clock_index(vr[i]) < 0) {
            cfmu_log(c, fmi3Error, "logStatusError", "%s: value reference %u is not a Clock", fn, vr[i]);
            return 0;
        }
    return 1;
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        fmi3Clock values[]) {
    CHECK("fmi3GetClock", GETTABLE);
    if (!clock_refs_ok(inst, "fmi3GetClock", valueReferences, nValueReferences, values)) return fmi3Error;
    for (size_t i = 0; i < nValueReferences; i++) {
        long k = clock_index(valueReferences[i]);
        values[i] = inst->clock_active[k];
        if (MODEL.clocks[k].output) inst->clock_active[k] = fmi3ClockInactive; /* reported once */
    }
    return fmi3OK;
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        const fmi3Clock values[]) {
    CHECK("fmi3SetClock", nValueReferences ? EventMode : SETTABLE);
    if (!clock_refs_ok(inst, "fmi3SetClock", valueReferences, nValueReferences, values)) return fmi3Error;
    for (size_t i = 0; i < nValueReferences; i++)
        if (MODEL.clocks[clock_index(valueReferences[i])].output) {
            cfmu_log(inst, fmi3Error, "logStatusError", "fmi3SetClock: value reference %u is an output clock",
                     valueReferences[i]);
            return fmi3Error;
        }
    for (size_t i = 0; i < nValueReferences; i++) {
        size_t k = (size_t)clock_index(valueReferences[i]);
        int rising = values[i] && !inst->clock_active[k];
        inst->clock_active[k] = values[i] ? fmi3ClockActive : fmi3ClockInactive;
        if (rising && MODEL.tick) MODEL.tick(inst, k); /* the clocked partition, evaluated at the tick */
    }
    if (MODEL.outputs) MODEL.outputs(inst->state);
    return fmi3OK;
}

/* The interval and shift of periodic clocks (constant: the values of the modelDescription). */
static fmi3Status periodic(fmi3Instance instance, const char *fn, const fmi3ValueReference vr[], size_t nvr,
                           fmi3Float64 out[], fmi3IntervalQualifier qualifiers[], int shift) {
    CHECK(fn, GETTABLE);
    if (!clock_refs_ok(inst, fn, vr, nvr, out)) return fmi3Error;
    if (qualifiers == NULL && !shift && nvr) return fail(inst, fn, "qualifiers is NULL");
    for (size_t i = 0; i < nvr; i++) {
        const Clock *k = &MODEL.clocks[clock_index(vr[i])];
        if (!(k->interval > 0)) {
            cfmu_log(inst, fmi3Error, "logStatusError", "%s: clock %u is triggered: it has no interval", fn, vr[i]);
            return fmi3Error;
        }
        out[i] = shift ? k->shift : k->interval;
        if (!shift) qualifiers[i] = fmi3IntervalUnchanged;
    }
    return fmi3OK;
}

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, fmi3Float64 intervals[],
                                  fmi3IntervalQualifier qualifiers[]) {
    return periodic(instance, "fmi3GetIntervalDecimal", valueReferences, nValueReferences, intervals, qualifiers, 0);
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, fmi3Float64 shifts[]) {
    return periodic(instance, "fmi3GetShiftDecimal", valueReferences, nValueReferences, shifts, NULL, 1);
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference valueReference,
                                               size_t *nDependencies) {
    (void)valueReference, (void)nDependencies;
    UNSUPPORTED("fmi3GetNumberOfVariableDependencies", "providesPerElementDependencies is false");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[], fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies) {
    (void)dependent, (void)elementIndicesOfDependent, (void)independents, (void)elementIndicesOfIndependents;
    (void)dependencyKinds, (void)nDependencies;
    UNSUPPORTED("fmi3GetVariableDependencies", "providesPerElementDependencies is false");
}

/* ---------------------------------------------------------------- FMU state */

#define SNAPSHOT_MAGIC 0x33554d53u /* "SMU3" */

typedef struct {
    unsigned magic;
    size_t state_size;
    Phase phase;
    fmi3Float64 time;
    fmi3Boolean terminated;
    unsigned char state[]; /* the model's State, copied with memcpy only */
} Snapshot;

static size_t snapshot_size(void) { return sizeof(Snapshot) + MODEL.state_size; }

static int is_snapshot(const Snapshot *s) {
    return s && s->magic == SNAPSHOT_MAGIC && s->state_size == MODEL.state_size;
}

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    CHECK("fmi3GetFMUState", ANY_PHASE);
    if (!FMUState) return fail(inst, "fmi3GetFMUState", "FMUState is NULL");
    Snapshot *s = *FMUState; /* non-NULL: a snapshot of ours to overwrite */
    if (s && !is_snapshot(s)) return fail(inst, "fmi3GetFMUState", "*FMUState is not an FMU state of this FMU");
    if (!s && !(s = malloc(snapshot_size()))) return fail(inst, "fmi3GetFMUState", "out of memory");
    s->magic = SNAPSHOT_MAGIC;
    s->state_size = MODEL.state_size;
    s->phase = inst->phase;
    s->time = inst->time;
    s->terminated = inst->terminated;
    memcpy(s->state, inst->state, MODEL.state_size);
    *FMUState = s;
    return fmi3OK;
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    CHECK("fmi3SetFMUState", ANY_PHASE);
    const Snapshot *s = FMUState;
    if (!is_snapshot(s)) return fail(inst, "fmi3SetFMUState", "not an FMU state of this FMU");
    inst->phase = s->phase;
    inst->time = s->time;
    inst->terminated = s->terminated;
    memcpy(inst->state, s->state, MODEL.state_size);
    return fmi3OK;
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    CHECK("fmi3FreeFMUState", ANY_PHASE);
    if (!FMUState) return fail(inst, "fmi3FreeFMUState", "FMUState is NULL");
    free(*FMUState);
    *FMUState = NULL;
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size) {
    CHECK("fmi3SerializedFMUStateSize", ANY_PHASE);
    if (!is_snapshot(FMUState) || !size)
        return fail(inst, "fmi3SerializedFMUStateSize", "not an FMU state of this FMU, or size is NULL");
    *size = snapshot_size();
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[],
                                 size_t size) {
    CHECK("fmi3SerializeFMUState", ANY_PHASE);
    if (!is_snapshot(FMUState) || !serializedState)
        return fail(inst, "fmi3SerializeFMUState", "not an FMU state of this FMU, or buffer is NULL");
    if (size < snapshot_size()) return fail(inst, "fmi3SerializeFMUState", "buffer too small");
    memcpy(serializedState, FMUState, snapshot_size());
    return fmi3OK;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState) {
    CHECK("fmi3DeserializeFMUState", ANY_PHASE);
    if (!serializedState || !FMUState) return fail(inst, "fmi3DeserializeFMUState", "NULL argument");
    Snapshot header;
    if (size != snapshot_size()) return fail(inst, "fmi3DeserializeFMUState", "wrong size");
    memcpy(&header, serializedState, sizeof header);
    if (!is_snapshot(&header)) return fail(inst, "fmi3DeserializeFMUState", "not a state of this FMU");
    Snapshot *s = malloc(size);
    if (!s) return fail(inst, "fmi3DeserializeFMUState", "out of memory");
    memcpy(s, serializedState, size);
    *FMUState = s;
    return fmi3OK;
}

/* ---------------------------------------------------------------- refused features */

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                        size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)unknowns, (void)nUnknowns, (void)knowns, (void)nKnowns, (void)seed, (void)nSeed;
    (void)sensitivity, (void)nSensitivity;
    UNSUPPORTED("fmi3GetDirectionalDerivative", "providesDirectionalDerivatives is false");
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)unknowns, (void)nUnknowns, (void)knowns, (void)nKnowns, (void)seed, (void)nSeed;
    (void)sensitivity, (void)nSensitivity;
    UNSUPPORTED("fmi3GetAdjointDerivative", "providesAdjointDerivatives is false");
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
    UNSUPPORTED("fmi3EnterConfigurationMode", "this FMU has no structural parameters");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
    UNSUPPORTED("fmi3ExitConfigurationMode", "this FMU has no structural parameters");
}

#define NO_CLOCKS "the intervals of this FMU's clocks are constant (fraction and set are refused)"

fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[],
                                   fmi3IntervalQualifier qualifiers[]) {
    (void)valueReferences, (void)nValueReferences, (void)counters, (void)resolutions, (void)qualifiers;
    UNSUPPORTED("fmi3GetIntervalFraction", NO_CLOCKS);
}

fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[]) {
    (void)valueReferences, (void)nValueReferences, (void)counters, (void)resolutions;
    UNSUPPORTED("fmi3GetShiftFraction", NO_CLOCKS);
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, const fmi3Float64 intervals[]) {
    (void)valueReferences, (void)nValueReferences, (void)intervals;
    UNSUPPORTED("fmi3SetIntervalDecimal", NO_CLOCKS);
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, const fmi3UInt64 counters[],
                                   const fmi3UInt64 resolutions[]) {
    (void)valueReferences, (void)nValueReferences, (void)counters, (void)resolutions;
    UNSUPPORTED("fmi3SetIntervalFraction", NO_CLOCKS);
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, const fmi3Float64 shifts[]) {
    (void)valueReferences, (void)nValueReferences, (void)shifts;
    UNSUPPORTED("fmi3SetShiftDecimal", NO_CLOCKS);
}

fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) {
    (void)valueReferences, (void)nValueReferences, (void)counters, (void)resolutions;
    UNSUPPORTED("fmi3SetShiftFraction", NO_CLOCKS);
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) {
    UNSUPPORTED("fmi3EvaluateDiscreteStates", "hasEventMode is false");
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime) {
    CHECK("fmi3UpdateDiscreteStates", EventMode);
    if (!discreteStatesNeedUpdate || !terminateSimulation || !nominalsOfContinuousStatesChanged ||
        !valuesOfContinuousStatesChanged || !nextEventTimeDefined || !nextEventTime)
        return fail(inst, "fmi3UpdateDiscreteStates", "an output argument is NULL");
    *discreteStatesNeedUpdate = *nextEventTimeDefined = fmi3False;
    *nextEventTime = 0;
    inst->states_changed = fmi3False;
    if (MODEL.update) MODEL.update(inst, discreteStatesNeedUpdate, nextEventTimeDefined, nextEventTime);
    if (MODEL.outputs) MODEL.outputs(inst->state);
    *terminateSimulation = inst->terminated;
    *nominalsOfContinuousStatesChanged = fmi3False;
    *valuesOfContinuousStatesChanged = inst->states_changed;
    for (size_t k = 0; k < MODEL.n_clocks; k++) inst->clock_active[k] = fmi3ClockInactive; /* FMI 3.0 2.2.8 */
    return fmi3OK;
}

/* Model Exchange */
#define ME_CHECK(fn, phases)                                                                    \
    CHECK(fn, phases);                                                                          \
    if (!inst->me) return fail(inst, fn, "not available in a Co-Simulation instance")

static int count_ok(const Instance *c, const char *fn, const void *array, size_t n, size_t expected) {
    if (n != expected) {
        cfmu_log(c, fmi3Error, "logStatusError", "%s: the count is %zu, this FMU has %zu", fn, n, expected);
        return 0;
    }
    if (n && !array) return fail(c, fn, "the array is NULL"), 0;
    return 1;
}

#define ME_GETTABLE (InitializationMode | EventMode | ContinuousTimeMode | Terminated)

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
    ME_CHECK("fmi3EnterContinuousTimeMode", EventMode);
    inst->phase = ContinuousTimeMode;
    return fmi3OK;
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    ME_CHECK("fmi3CompletedIntegratorStep", ContinuousTimeMode);
    if (!enterEventMode || !terminateSimulation) return fail(inst, "fmi3CompletedIntegratorStep", "NULL argument");
    *enterEventMode = fmi3False;
    *terminateSimulation = inst->terminated;
    return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
    ME_CHECK("fmi3SetTime", EventMode | ContinuousTimeMode);
    if (!isfinite(time)) return fail(inst, "fmi3SetTime", "time is not finite");
    inst->time = time;
    return fmi3OK;
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    ME_CHECK("fmi3SetContinuousStates", ContinuousTimeMode);
    if (!count_ok(inst, "fmi3SetContinuousStates", continuousStates, nContinuousStates, MODEL.nx)) return fmi3Error;
    if (MODEL.nx) MODEL.set_x(inst->state, continuousStates);
    if (MODEL.outputs) MODEL.outputs(inst->state);
    return fmi3OK;
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates) {
    ME_CHECK("fmi3GetContinuousStateDerivatives", ME_GETTABLE);
    if (!count_ok(inst, "fmi3GetContinuousStateDerivatives", derivatives, nContinuousStates, MODEL.nx))
        return fmi3Error;
    if (MODEL.nx) MODEL.get_dx(inst->state, inst->time, derivatives);
    return fmi3OK;
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[], size_t nEventIndicators) {
    ME_CHECK("fmi3GetEventIndicators", ME_GETTABLE);
    if (!count_ok(inst, "fmi3GetEventIndicators", eventIndicators, nEventIndicators, MODEL.nz)) return fmi3Error;
    if (MODEL.nz) MODEL.get_z(inst->state, inst->time, eventIndicators);
    return fmi3OK;
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[], size_t nContinuousStates) {
    ME_CHECK("fmi3GetContinuousStates", ME_GETTABLE);
    if (!count_ok(inst, "fmi3GetContinuousStates", continuousStates, nContinuousStates, MODEL.nx)) return fmi3Error;
    if (MODEL.nx) MODEL.get_x(inst->state, continuousStates);
    return fmi3OK;
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[],
                                             size_t nContinuousStates) {
    ME_CHECK("fmi3GetNominalsOfContinuousStates", ANY_PHASE);
    if (!count_ok(inst, "fmi3GetNominalsOfContinuousStates", nominals, nContinuousStates, MODEL.nx)) return fmi3Error;
    for (size_t i = 0; i < nContinuousStates; i++) nominals[i] = 1.0;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators) {
    ME_CHECK("fmi3GetNumberOfEventIndicators", ANY_PHASE);
    if (!nEventIndicators) return fail(inst, "fmi3GetNumberOfEventIndicators", "NULL argument");
    *nEventIndicators = MODEL.nz;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates) {
    ME_CHECK("fmi3GetNumberOfContinuousStates", ANY_PHASE);
    if (!nContinuousStates) return fail(inst, "fmi3GetNumberOfContinuousStates", "NULL argument");
    *nContinuousStates = MODEL.nx;
    return fmi3OK;
}

/* ---------------------------------------------------------------- Co-Simulation */

fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
    CHECK("fmi3EnterStepMode", EventMode);
    inst->phase = StepMode;
    return fmi3OK;
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, const fmi3Int32 orders[], fmi3Float64 values[],
                                    size_t nValues) {
    (void)valueReferences, (void)nValueReferences, (void)orders, (void)values, (void)nValues;
    UNSUPPORTED("fmi3GetOutputDerivatives", "maxOutputDerivativeOrder is 0");
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
                      fmi3Float64 *lastSuccessfulTime) {
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK("fmi3DoStep", StepMode);
    if (!eventHandlingNeeded || !terminateSimulation || !earlyReturn || !lastSuccessfulTime)
        return fail(inst, "fmi3DoStep", "an output argument is NULL");
    if (!isfinite(currentCommunicationPoint) || !(communicationStepSize > 0) || !isfinite(communicationStepSize))
        return fail(inst, "fmi3DoStep", "needs a finite currentCommunicationPoint and communicationStepSize > 0");
    if (inst->terminated) {
        cfmu_log(inst, fmi3Error, "logStatusError",
                 "fmi3DoStep: the FMU asked to end the simulation at t = %g; call fmi3Terminate", inst->time);
        return fmi3Error;
    }
    const fmi3Float64 end = currentCommunicationPoint + communicationStepSize;
    inst->event_needed = fmi3False;
    inst->stopped_at = end;
    fmi3Status status = MODEL.step(inst, currentCommunicationPoint, communicationStepSize);
    if (status == fmi3OK || status == fmi3Warning) {
        inst->time = inst->early_return_allowed ? inst->stopped_at : end;
        if (MODEL.outputs) MODEL.outputs(inst->state);
    }
    *eventHandlingNeeded = inst->event_mode_used && inst->event_needed;
    *terminateSimulation = inst->terminated;
    *earlyReturn = inst->time < end;
    *lastSuccessfulTime = inst->time;
    return status;
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime) {
    (void)clockReference, (void)activationTime;
    UNSUPPORTED("fmi3ActivateModelPartition", "this FMU offers no Scheduled Execution");
}
