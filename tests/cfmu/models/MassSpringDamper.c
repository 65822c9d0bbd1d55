/* MassSpringDamper (Model Exchange and Co-Simulation): the example system's plant
 * (fmus/mass_spring_damper.py) in C: m x'' + c x' + k x = F; states x, v (outputs), input F,
 * parameters m 1, c 0.4, k 4. Co-Simulation: 10 classical RK4 steps per fmi2DoStep, F held. */
#include "cfmu.h"

enum { VR_X = 1, VR_V, VR_DER_X, VR_DER_V, VR_F, VR_M, VR_C, VR_K };

typedef struct {
    fmi2Real x, v, F, m, c, k;
} State;

static void start(void *s) { *(State *)s = (State){.m = 1.0, .c = 0.4, .k = 4.0}; }

static void f(const State *s, const fmi2Real y[2], fmi2Real dy[2]) {
    dy[0] = y[1];
    dy[1] = (s->F - s->c * y[1] - s->k * y[0]) / s->m;
}

static VarStatus get_real(const void *s, fmi2ValueReference vr, fmi2Real *value) {
    const State *st = s;
    fmi2Real y[2] = {st->x, st->v}, dy[2];
    f(st, y, dy);
    switch (vr) {
    case VR_X: *value = st->x; return VarOK;
    case VR_V: *value = st->v; return VarOK;
    case VR_DER_X: *value = dy[0]; return VarOK;
    case VR_DER_V: *value = dy[1]; return VarOK;
    case VR_F: *value = st->F; return VarOK;
    case VR_M: *value = st->m; return VarOK;
    case VR_C: *value = st->c; return VarOK;
    case VR_K: *value = st->k; return VarOK;
    default: return VarUnknown;
    }
}

static VarStatus set_real(void *s, fmi2ValueReference vr, fmi2Real value, int initializing) {
    State *st = s;
    if (vr == VR_F) {
        st->F = value;
        return VarOK;
    }
    if (vr < VR_X || vr > VR_K) return VarUnknown;
    if (!initializing || vr == VR_DER_X || vr == VR_DER_V) return VarNotSettable;
    switch (vr) {
    case VR_X: st->x = value; return VarOK;
    case VR_V: st->v = value; return VarOK;
    case VR_M:
        if (!(value > 0)) return VarOutOfRange;
        st->m = value;
        return VarOK;
    case VR_C: st->c = value; return VarOK;
    default: st->k = value; return VarOK;
    }
}

static fmi2Status step(Instance *c, fmi2Real t, fmi2Real h) {
    (void)t;
    State *s = c->state;
    fmi2Real x[2] = {s->x, s->v}, k1[2], k2[2], k3[2], k4[2], y[2], d = h / 10;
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
    s->x = x[0];
    s->v = x[1];
    return fmi2OK;
}

static void get_x(const void *s, fmi2Real x[]) {
    x[0] = ((const State *)s)->x;
    x[1] = ((const State *)s)->v;
}

static void set_x(void *s, const fmi2Real x[]) {
    ((State *)s)->x = x[0];
    ((State *)s)->v = x[1];
}

static void get_dx(const void *s, fmi2Real t, fmi2Real dx[]) {
    (void)t;
    const State *st = s;
    fmi2Real y[2] = {st->x, st->v};
    f(st, y, dx);
}

const Model MODEL = {
    .guid = "{b0a1c2d3-0e4f-4a5b-8c6d-7e8f9a0b1c06}",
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
