/* VanDerPol3 (FMI 3.0, Model Exchange and Co-Simulation): models/VanDerPol.c in FMI 3.0.
 * x0' = x1, x1' = mu (1 - x0^2) x1 - x0, starts x0 2, x1 0, mu 1; no event indicators.
 * Co-Simulation: 10 classical RK4 steps per fmi3DoStep (as VanDerPol's fmi2DoStep). */
#include <stddef.h>

#include "cfmu3.h"

enum { VR_X0 = 1, VR_DER_X0, VR_X1, VR_DER_X1, VR_MU };

typedef struct {
    fmi3Float64 x0, der_x0, x1, der_x1, mu;
} State;

static void f(const State *s, const fmi3Float64 x[2], fmi3Float64 dx[2]) {
    dx[0] = x[1];
    dx[1] = s->mu * ((1.0 - x[0] * x[0]) * x[1]) - x[0];
}

static void outputs(void *s) {
    State *st = s;
    fmi3Float64 x[2] = {st->x0, st->x1}, dx[2];
    f(st, x, dx);
    st->der_x0 = dx[0];
    st->der_x1 = dx[1];
}

static void start(void *s) {
    *(State *)s = (State){.x0 = 2.0, .x1 = 0.0, .mu = 1.0};
    outputs(s);
}

static const Variable VARIABLES[] = {
    {VR_X0, TFloat64, 1, offsetof(State, x0), SetInit},
    {VR_DER_X0, TFloat64, 1, offsetof(State, der_x0), SetNever},
    {VR_X1, TFloat64, 1, offsetof(State, x1), SetInit},
    {VR_DER_X1, TFloat64, 1, offsetof(State, der_x1), SetNever},
    {VR_MU, TFloat64, 1, offsetof(State, mu), SetInit},
};

static fmi3Status step(Instance *c, fmi3Float64 t, fmi3Float64 h) {
    (void)t;
    State *s = c->state;
    fmi3Float64 x[2] = {s->x0, s->x1}, k1[2], k2[2], k3[2], k4[2], y[2], d = h / 10;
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
    return fmi3OK;
}

static void get_x(const void *s, fmi3Float64 x[]) {
    x[0] = ((const State *)s)->x0;
    x[1] = ((const State *)s)->x1;
}

static void set_x(void *s, const fmi3Float64 x[]) {
    ((State *)s)->x0 = x[0];
    ((State *)s)->x1 = x[1];
    outputs(s);
}

static void get_dx(const void *s, fmi3Float64 t, fmi3Float64 dx[]) {
    (void)t;
    const State *st = s;
    fmi3Float64 x[2] = {st->x0, st->x1};
    f(st, x, dx);
}

const Model MODEL = {
    .token = "{b0a1c2d3-0e4f-4a5b-8c6d-7e8f9a0b1c32}",
    .state_size = sizeof(State),
    .variables = VARIABLES,
    .n_variables = sizeof VARIABLES / sizeof VARIABLES[0],
    .start = start,
    .outputs = outputs,
    .step = step,
    .model_exchange = fmi3True,
    .nx = 2,
    .get_x = get_x,
    .set_x = set_x,
    .get_dx = get_dx,
};
