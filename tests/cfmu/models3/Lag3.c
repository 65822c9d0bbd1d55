/* Lag3: first-order lag y' = (u - y) / T; y depends on no input at a communication point.
 *
 * Stepped exactly for u held constant over the step: y += (u - y) (1 - exp(-h / T)), so
 * from y(0) = y0 under a constant u, y(t) = u + (y0 - u) exp(-t / T) up to rounding. */
#include <math.h>
#include <stddef.h>

#include "cfmu3.h"

enum { VR_U = 1, VR_Y, VR_T };

typedef struct {
    fmi3Float64 u, y, T;
} State;

static void start(void *s) { *(State *)s = (State){.u = 1.0, .y = 0.0, .T = 0.5}; }

static const Variable VARIABLES[] = {
    {VR_U, TFloat64, 1, offsetof(State, u), SetAlways},
    {VR_Y, TFloat64, 1, offsetof(State, y), SetInit}, /* initial="exact": its start may be set */
    {VR_T, TFloat64, 1, offsetof(State, T), SetInit},
};

static const char *invalid(const void *s) {
    return ((const State *)s)->T > 0 ? NULL : "parameter T (value reference 3) must be > 0";
}

static fmi3Status step(Instance *c, fmi3Float64 t, fmi3Float64 h) {
    (void)t;
    State *s = c->state;
    s->y += (s->u - s->y) * -expm1(-h / s->T);
    return fmi3OK;
}

const Model MODEL = {
    .token = "{5d2a8c41-7e3b-4f9a-b1c6-2e4f6a8b0d73}",
    .state_size = sizeof(State),
    .variables = VARIABLES,
    .n_variables = sizeof VARIABLES / sizeof VARIABLES[0],
    .start = start,
    .invalid = invalid,
    .step = step,
};
