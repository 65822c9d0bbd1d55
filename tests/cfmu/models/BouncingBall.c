/* BouncingBall (Model Exchange only): a ball dropped from h0, h'' = -g, bouncing on the floor
 * with restitution e. State event: the event indicator z = h crosses zero from above; at the
 * event (fmi2NewDiscreteStates) v := -e v with h := 0 (valuesOfContinuousStatesChanged).
 * Analytic: first impact at sqrt(2 h0 / g), apex n at e^(2n) h0, flight n lasts 2 e^n v1 / g.
 */
#include "cfmu.h"

enum { VR_H = 1, VR_V, VR_DER_H, VR_DER_V, VR_G, VR_E, VR_BOUNCES };

typedef struct {
    fmi2Real h, v;
    fmi2Real g, e;
    fmi2Integer bounces;
} State;

static void start(void *s) { *(State *)s = (State){.h = 1.0, .v = 0.0, .g = 9.81, .e = 0.7}; }

static VarStatus get_real(const void *s, fmi2ValueReference vr, fmi2Real *value) {
    const State *st = s;
    switch (vr) {
    case VR_H: *value = st->h; return VarOK;
    case VR_V: *value = st->v; return VarOK;
    case VR_DER_H: *value = st->v; return VarOK;
    case VR_DER_V: *value = -st->g; return VarOK;
    case VR_G: *value = st->g; return VarOK;
    case VR_E: *value = st->e; return VarOK;
    default: return VarUnknown;
    }
}

static VarStatus set_real(void *s, fmi2ValueReference vr, fmi2Real value, int initializing) {
    State *st = s;
    if (vr < VR_H || vr > VR_E) return VarUnknown;
    if (!initializing || vr == VR_DER_H || vr == VR_DER_V) return VarNotSettable;
    switch (vr) {
    case VR_H: st->h = value; return VarOK;
    case VR_V: st->v = value; return VarOK;
    case VR_G: st->g = value; return VarOK;
    default:
        if (!(value >= 0 && value <= 1)) return VarOutOfRange;
        st->e = value;
        return VarOK;
    }
}

static VarStatus get_integer(const void *s, fmi2ValueReference vr, fmi2Integer *value) {
    if (vr != VR_BOUNCES) return VarUnknown;
    *value = ((const State *)s)->bounces;
    return VarOK;
}

static void get_x(const void *s, fmi2Real x[]) {
    x[0] = ((const State *)s)->h;
    x[1] = ((const State *)s)->v;
}

static void set_x(void *s, const fmi2Real x[]) {
    ((State *)s)->h = x[0];
    ((State *)s)->v = x[1];
}

static void get_dx(const void *s, fmi2Real t, fmi2Real dx[]) {
    (void)t;
    dx[0] = ((const State *)s)->v;
    dx[1] = -((const State *)s)->g;
}

static void get_z(const void *s, fmi2Real t, fmi2Real z[]) {
    (void)t;
    z[0] = ((const State *)s)->h;
}

static void event(Instance *c, fmi2EventInfo *info) {
    State *s = c->state;
    if (s->h <= 0 && s->v < 0) {
        s->h = 0;
        s->v = -s->e * s->v;
        s->bounces++;
        info->valuesOfContinuousStatesChanged = fmi2True;
    }
}

const Model MODEL = {
    .guid = "{b0a1c2d3-0e4f-4a5b-8c6d-7e8f9a0b1c01}",
    .state_size = sizeof(State),
    .model_exchange = fmi2True,
    .nx = 2,
    .nz = 1,
    .start = start,
    .get_real = get_real,
    .set_real = set_real,
    .get_integer = get_integer,
    .get_x = get_x,
    .set_x = set_x,
    .get_dx = get_dx,
    .get_z = get_z,
    .event = event,
};
