/* Gain: y = k u with direct feedthrough, the cheapest calls possible (speed benchmarks). */
#include "cfmu.h"

enum { VR_U = 1, VR_Y, VR_K };

typedef struct {
    fmi2Real u, k;
} State;

#ifndef GAIN_START_HOOK /* Leak.c: what its every instantiation does besides */
#define GAIN_START_HOOK() ((void)0)
#endif

static void start(void *s) {
    GAIN_START_HOOK();
    *(State *)s = (State){.u = 0.0, .k = -1.0};
}

static VarStatus get_real(const void *s, fmi2ValueReference vr, fmi2Real *value) {
    const State *st = s;
    switch (vr) {
    case VR_U: *value = st->u; return VarOK;
    case VR_Y: *value = st->k * st->u; return VarOK;
    case VR_K: *value = st->k; return VarOK;
    default: return VarUnknown;
    }
}

static VarStatus set_real(void *s, fmi2ValueReference vr, fmi2Real value, int initializing) {
    State *st = s;
    switch (vr) {
    case VR_U: st->u = value; return VarOK;
    case VR_Y: return VarNotSettable;
    case VR_K:
        if (!initializing) return VarNotSettable;
        st->k = value;
        return VarOK;
    default: return VarUnknown;
    }
}

static fmi2Status step(Instance *c, fmi2Real t, fmi2Real h) {
    (void)c, (void)t, (void)h; /* memoryless */
    return fmi2OK;
}

#ifndef GAIN_GUID /* Once.c builds this model under another GUID, one instance per process */
#define GAIN_GUID "{0d6f4c1b-7e2a-4f59-b3c8-9a1e5d2f4b07}"
#define GAIN_ONCE fmi2False
#endif

const Model MODEL = {
    .guid = GAIN_GUID,
    .once = GAIN_ONCE,
    .state_size = sizeof(State),
    .start = start,
    .get_real = get_real,
    .set_real = set_real,
    .step = step,
};
