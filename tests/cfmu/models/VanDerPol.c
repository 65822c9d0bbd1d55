/* VanDerPol (Model Exchange and Co-Simulation): x0' = x1, x1' = mu (1 - x0^2) x1 - x0, starts
 * x0 2, x1 0, mu 1 (the Reference-FMUs' VanDerPol). Co-Simulation: 10 classical RK4 steps per
 * fmi2DoStep. */
#include "cfmu.h"

enum { VR_X0 = 1, VR_X1, VR_DER_X0, VR_DER_X1, VR_MU };

typedef struct {
    fmi2Real x0, x1, mu;
} State;

static void start(void *s) { *(State *)s = (State){.x0 = 2.0, .x1 = 0.0, .mu = 1.0}; }

static void f(const State *s, const fmi2Real x[2], fmi2Real dx[2]) {
    dx[0] = x[1];
    dx[1] = s->mu * ((1.0 - x[0] * x[0]) * x[1]) - x[0];
}

static VarStatus get_real(const void *s, fmi2ValueReference vr, fmi2Real *value) {
    const State *st = s;
    fmi2Real x[2] = {st->x0, st->x1}, dx[2];
    f(st, x, dx);
    switch (vr) {
    case VR_X0: *value = st->x0; return VarOK;
    case VR_X1: *value = st->x1; return VarOK;
    case VR_DER_X0: *value = dx[0]; return VarOK;
    case VR_DER_X1: *value = dx[1]; return VarOK;
    case VR_MU: *value = st->mu; return VarOK;
    default: return VarUnknown;
    }
}

static VarStatus set_real(void *s, fmi2ValueReference vr, fmi2Real value, int initializing) {
    State *st = s;
    if (vr < VR_X0 || vr > VR_MU) return VarUnknown;
    if (!initializing || vr == VR_DER_X0 || vr == VR_DER_X1) return VarNotSettable;
    if (vr == VR_X0) st->x0 = value;
    else if (vr == VR_X1) st->x1 = value;
    else st->mu = value;
    return VarOK;
}

static fmi2Status step(Instance *c, fmi2Real t, fmi2Real h) {
    (void)t;
    State *s = c->state;
    fmi2Real x[2] = {s->x0, s->x1}, k1[2], k2[2], k3[2], k4[2], y[2], d = h / 10;
    for (int n = 0; n < 10; n++) {
        f(s, x, k1);
        for (int i = 0; i < 2; i++) y[i] = x[i] + d / 2 * k1[i];
        f(s, y, k2);
        for (int i = 0; i < 2; i++) y[i] = x[i] + d / 2 * k2[i];
        f(s, y, k3);
        for (int i = 0; i < 2; i++) y[i] = x[i] + d * k3[i];
        f(s, y, k4);
        for (int i = 0; i < 2; i++) x[i] += d / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    }
    s->x0 = x[0];
    s->x1 = x[1];
    return fmi2OK;
}

static void get_x(const void *s, fmi2Real x[]) {
    x[0] = ((const State *)s)->x0;
    x[1] = ((const State *)s)->x1;
}

static void set_x(void *s, const fmi2Real x[]) {
    ((State *)s)->x0 = x[0];
    ((State *)s)->x1 = x[1];
}

static void get_dx(const void *s, fmi2Real t, fmi2Real dx[]) {
    (void)t;
    const State *st = s;
    fmi2Real x[2] = {st->x0, st->x1};
    f(st, x, dx);
}

const Model MODEL = {
    .guid = "{b0a1c2d3-0e4f-4a5b-8c6d-7e8f9a0b1c02}",
    .state_size = sizeof(State),
    .model_exchange = fmi2True,
    .nx = 2,
    .start = start,
    .get_real = get_real,
    .set_real = set_real,
    .step = step,
    .get_x = get_x,
    .set_x = set_x,
    .get_dx = get_dx,
};
