/* Vector: y = u[1] + u[2] + u[3], a vector input flattened into scalars as FMI 2.0 FMUs do it. */
#include "cfmu.h"

enum { VR_U1 = 1, VR_U2, VR_U3, VR_Y };

typedef struct {
    fmi2Real u[3];
} State;

static void start(void *s) { *(State *)s = (State){.u = {1.0, 2.0, 3.0}}; }

static VarStatus get_real(const void *s, fmi2ValueReference vr, fmi2Real *value) {
    const State *st = s;
    if (vr >= VR_U1 && vr <= VR_U3) {
        *value = st->u[vr - VR_U1];
        return VarOK;
    }
    if (vr == VR_Y) {
        *value = st->u[0] + st->u[1] + st->u[2];
        return VarOK;
    }
    return VarUnknown;
}

static VarStatus set_real(void *s, fmi2ValueReference vr, fmi2Real value, int initializing) {
    State *st = s;
    (void)initializing;
    if (vr >= VR_U1 && vr <= VR_U3) {
        st->u[vr - VR_U1] = value;
        return VarOK;
    }
    return vr == VR_Y ? VarNotSettable : VarUnknown;
}

static fmi2Status step(Instance *c, fmi2Real t, fmi2Real h) {
    (void)c, (void)t, (void)h; /* memoryless */
    return fmi2OK;
}

const Model MODEL = {
    .guid = "{7c1e2d3a-4b5f-4e6a-9d8c-1f2e3a4b5c06}",
    .state_size = sizeof(State),
    .start = start,
    .get_real = get_real,
    .set_real = set_real,
    .step = step,
};
