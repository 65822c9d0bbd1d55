/* Dahlquist (Model Exchange and Co-Simulation): x' = -k x, x(0) = 1, k = 1; exact solution
 * exp(-k t). Co-Simulation steps it exactly: x *= exp(-k h). */
#include <math.h>

#include "cfmu.h"

enum { VR_X = 1, VR_DER_X, VR_K };

typedef struct {
    fmi2Real x, k;
} State;

static void start(void *s) { *(State *)s = (State){.x = 1.0, .k = 1.0}; }

static VarStatus get_real(const void *s, fmi2ValueReference vr, fmi2Real *value) {
    const State *st = s;
    switch (vr) {
    case VR_X: *value = st->x; return VarOK;
    case VR_DER_X: *value = -st->k * st->x; return VarOK;
    case VR_K: *value = st->k; return VarOK;
    default: return VarUnknown;
    }
}

static VarStatus set_real(void *s, fmi2ValueReference vr, fmi2Real value, int initializing) {
    State *st = s;
    if (vr < VR_X || vr > VR_K) return VarUnknown;
    if (!initializing || vr == VR_DER_X) return VarNotSettable;
    if (vr == VR_X) st->x = value;
    else st->k = value;
    return VarOK;
}

static fmi2Status step(Instance *c, fmi2Real t, fmi2Real h) {
    (void)t;
    State *s = c->state;
    s->x *= exp(-s->k * h);
    return fmi2OK;
}

static void get_x(const void *s, fmi2Real x[]) { x[0] = ((const State *)s)->x; }

static void set_x(void *s, const fmi2Real x[]) { ((State *)s)->x = x[0]; }

static void get_dx(const void *s, fmi2Real t, fmi2Real dx[]) {
    (void)t;
    dx[0] = -((const State *)s)->k * ((const State *)s)->x;
}

const Model MODEL = {
    .guid = "{b0a1c2d3-0e4f-4a5b-8c6d-7e8f9a0b1c03}",
    .state_size = sizeof(State),
    .model_exchange = fmi2True,
    .nx = 1,
    .start = start,
    .get_real = get_real,
    .set_real = set_real,
    .step = step,
    .get_x = get_x,
    .set_x = set_x,
    .get_dx = get_dx,
};
