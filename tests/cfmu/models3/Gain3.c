/* Gain3: array gain y = k u (u, y: Float64[3]) with direct feedthrough, plus a matrix
 * product My = M u[1:2] (M: Float64[2, 2] parameter, row-major), an Int32 step counter and
 * a Boolean output positive = y[1] > 0 -- FMI 3.0 arrays and types a host must map. */
#include <stddef.h>

#include "cfmu3.h"

enum { VR_U = 1, VR_Y, VR_K, VR_COUNT, VR_POSITIVE, VR_M, VR_MY };

typedef struct {
    fmi3Float64 u[3], y[3], k, M[2][2], My[2];
    fmi3Int32 count;
    fmi3Boolean positive;
} State;

static void start(void *s) {
    *(State *)s = (State){.u = {1.0, -2.0, 3.0}, .k = 2.0, .M = {{1.0, 2.0}, {3.0, 4.0}}, .count = 0};
}

static const Variable VARIABLES[] = {
    {VR_U, TFloat64, 3, offsetof(State, u), SetAlways},
    {VR_Y, TFloat64, 3, offsetof(State, y), SetNever},
    {VR_K, TFloat64, 1, offsetof(State, k), SetInit},
    {VR_COUNT, TInt32, 1, offsetof(State, count), SetInit}, /* initial="exact" */
    {VR_POSITIVE, TBoolean, 1, offsetof(State, positive), SetNever},
    {VR_M, TFloat64, 4, offsetof(State, M), SetInit},
    {VR_MY, TFloat64, 2, offsetof(State, My), SetNever},
};

static void outputs(void *s) {
    State *st = s;
    for (int i = 0; i < 3; i++) st->y[i] = st->k * st->u[i];
    for (int i = 0; i < 2; i++) st->My[i] = st->M[i][0] * st->u[0] + st->M[i][1] * st->u[1];
    st->positive = st->y[0] > 0;
}

static fmi3Status step(Instance *c, fmi3Float64 t, fmi3Float64 h) {
    (void)t, (void)h;
    ((State *)c->state)->count++;
    return fmi3OK;
}

const Model MODEL = {
    .token = "{3b1f7e2a-9c4d-4e5f-8a6b-0c1d2e3f4a51}",
    .state_size = sizeof(State),
    .variables = VARIABLES,
    .n_variables = sizeof VARIABLES / sizeof VARIABLES[0],
    .start = start,
    .outputs = outputs,
    .step = step,
};
