/* BouncingBall3 (FMI 3.0 Model Exchange only): models/BouncingBall.c in FMI 3.0. h'' = -g from
 * h 1, v 0; event indicator z = h; at the event (fmi3UpdateDiscreteStates) v := -e v, h := 0
 * (valuesOfContinuousStatesChanged), and Int32 `bounces` counts them. */
#include <stddef.h>

#include "cfmu3.h"

enum { VR_H = 1, VR_DER_H, VR_V, VR_DER_V, VR_G, VR_E, VR_BOUNCES };

typedef struct {
    fmi3Float64 h, der_h, v, der_v, g, e;
    fmi3Int32 bounces;
} State;

static void start(void *s) { *(State *)s = (State){.h = 1.0, .g = 9.81, .e = 0.7, .der_v = -9.81}; }

static const Variable VARIABLES[] = {
    {VR_H, TFloat64, 1, offsetof(State, h), SetInit},
    {VR_DER_H, TFloat64, 1, offsetof(State, der_h), SetNever},
    {VR_V, TFloat64, 1, offsetof(State, v), SetInit},
    {VR_DER_V, TFloat64, 1, offsetof(State, der_v), SetNever},
    {VR_G, TFloat64, 1, offsetof(State, g), SetInit},
    {VR_E, TFloat64, 1, offsetof(State, e), SetInit},
    {VR_BOUNCES, TInt32, 1, offsetof(State, bounces), SetNever},
};

static void outputs(void *s) {
    State *st = s;
    st->der_h = st->v;
    st->der_v = -st->g;
}

static const char *invalid(const void *s) {
    const State *st = s;
    return st->e >= 0 && st->e <= 1 ? NULL : "parameter e (value reference 6) must be in [0, 1]";
}

static void update(Instance *c, fmi3Boolean *again, fmi3Boolean *nextDefined, fmi3Float64 *next) {
    (void)again, (void)nextDefined, (void)next;
    State *s = c->state;
    if (s->h <= 0 && s->v < 0) {
        s->h = 0;
        s->v = -s->e * s->v;
        s->bounces++;
        c->states_changed = fmi3True;
    }
}

static void get_x(const void *s, fmi3Float64 x[]) {
    x[0] = ((const State *)s)->h;
    x[1] = ((const State *)s)->v;
}

static void set_x(void *s, const fmi3Float64 x[]) {
    ((State *)s)->h = x[0];
    ((State *)s)->v = x[1];
}

static void get_dx(const void *s, fmi3Float64 t, fmi3Float64 dx[]) {
    (void)t;
    dx[0] = ((const State *)s)->v;
    dx[1] = -((const State *)s)->g;
}

static void get_z(const void *s, fmi3Float64 t, fmi3Float64 z[]) {
    (void)t;
    z[0] = ((const State *)s)->h;
}

const Model MODEL = {
    .token = "{b0a1c2d3-0e4f-4a5b-8c6d-7e8f9a0b1c31}",
    .state_size = sizeof(State),
    .variables = VARIABLES,
    .n_variables = sizeof VARIABLES / sizeof VARIABLES[0],
    .start = start,
    .invalid = invalid,
    .outputs = outputs,
    .update = update,
    .model_exchange = fmi3True,
    .nx = 2,
    .nz = 1,
    .get_x = get_x,
    .set_x = set_x,
    .get_dx = get_dx,
    .get_z = get_z,
};
