/* Integrators3: n integrators whose number is a structural parameter (FMI 3.0 2.4.7.4).
 *
 * n (UInt64 structuralParameter, 1 .. 8, start 2) sizes the Float64 arrays u (input, start 1
 * for every element), k (parameter, start 1) and x (output, start 0): x[i]' = k[i] u[i],
 * integrated exactly for u held over a step (x[i] += k[i] u[i] h). total = sum of x is a
 * scalar output that sees every element. Setting n changes the arrays' sizes for every
 * get/set after it (set it in Instantiated state, before the arrays). */
#include <stddef.h>

#include "cfmu3.h"

#define NMAX 8
enum { VR_N = 1, VR_U, VR_K, VR_X, VR_TOTAL };

typedef struct {
    fmi3UInt64 n;
    fmi3Float64 u[NMAX], k[NMAX], x[NMAX], total;
} State;

static void start(void *p) {
    State *s = p;
    *s = (State){.n = 2};
    for (int i = 0; i < NMAX; i++) s->u[i] = s->k[i] = 1.0;
}

static const Variable VARIABLES[] = {
    {VR_N, TUInt64, 1, offsetof(State, n), SetInit},
    {VR_U, TFloat64, NMAX, offsetof(State, u), SetAlways},
    {VR_K, TFloat64, NMAX, offsetof(State, k), SetInit},
    {VR_X, TFloat64, NMAX, offsetof(State, x), SetNever},
    {VR_TOTAL, TFloat64, 1, offsetof(State, total), SetNever},
};

static size_t size(const void *p, const Variable *v) {
    const State *s = p;
    return v->size == NMAX && s->n <= NMAX ? (size_t)s->n : v->size;
}

static const char *invalid(const void *p) {
    const State *s = p;
    return s->n >= 1 && s->n <= NMAX ? NULL : "n must be 1 .. 8";
}

static void outputs(void *p) {
    State *s = p;
    s->total = 0;
    for (fmi3UInt64 i = 0; i < s->n && i < NMAX; i++) s->total += s->x[i];
}

static fmi3Status step(Instance *c, fmi3Float64 t, fmi3Float64 h) {
    (void)t;
    State *s = c->state;
    for (fmi3UInt64 i = 0; i < s->n; i++) s->x[i] += s->k[i] * s->u[i] * h;
    return fmi3OK;
}

const Model MODEL = {
    .token = "{e3b8c1d5-6f2a-4d97-a0c4-9b7e5f1d2c68}",
    .state_size = sizeof(State),
    .variables = VARIABLES,
    .n_variables = sizeof VARIABLES / sizeof VARIABLES[0],
    .start = start,
    .invalid = invalid,
    .outputs = outputs,
    .step = step,
    .size = size,
};
