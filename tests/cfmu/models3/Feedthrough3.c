/* Feedthrough3: each input copied to the output of the same type, visible right after
 * fmi3Set* -- Float64 (unit m), Float32, Int32, Boolean, an Enumeration (Int64 storage, as
 * FMI 3.0 gets and sets it) and an Int32[2] array. No String: fmi3.c has none (its
 * fmi3Get/SetString accept only the empty call). */
#include <stddef.h>

#include "cfmu3.h"

enum { VR_REAL_IN = 1, VR_F32_IN, VR_INT_IN, VR_BOOL_IN, VR_ENUM_IN, VR_ARR_IN,
       VR_REAL_OUT = 11, VR_F32_OUT, VR_INT_OUT, VR_BOOL_OUT, VR_ENUM_OUT, VR_ARR_OUT };

typedef struct {
    fmi3Float64 real_in, real_out;
    fmi3Float32 f32_in, f32_out;
    fmi3Int32 int_in, int_out, arr_in[2], arr_out[2];
    fmi3Boolean bool_in, bool_out;
    fmi3Int64 enum_in, enum_out;
} State;

static void start(void *s) { *(State *)s = (State){.enum_in = 1, .arr_in = {1, 2}}; }

static const Variable VARIABLES[] = {
    {VR_REAL_IN, TFloat64, 1, offsetof(State, real_in), SetAlways},
    {VR_F32_IN, TFloat32, 1, offsetof(State, f32_in), SetAlways},
    {VR_INT_IN, TInt32, 1, offsetof(State, int_in), SetAlways},
    {VR_BOOL_IN, TBoolean, 1, offsetof(State, bool_in), SetAlways},
    {VR_ENUM_IN, TInt64, 1, offsetof(State, enum_in), SetAlways},
    {VR_ARR_IN, TInt32, 2, offsetof(State, arr_in), SetAlways},
    {VR_REAL_OUT, TFloat64, 1, offsetof(State, real_out), SetNever},
    {VR_F32_OUT, TFloat32, 1, offsetof(State, f32_out), SetNever},
    {VR_INT_OUT, TInt32, 1, offsetof(State, int_out), SetNever},
    {VR_BOOL_OUT, TBoolean, 1, offsetof(State, bool_out), SetNever},
    {VR_ENUM_OUT, TInt64, 1, offsetof(State, enum_out), SetNever},
    {VR_ARR_OUT, TInt32, 2, offsetof(State, arr_out), SetNever},
};

static void outputs(void *s) {
    State *st = s;
    st->real_out = st->real_in;
    st->f32_out = st->f32_in;
    st->int_out = st->int_in;
    st->bool_out = st->bool_in;
    st->enum_out = st->enum_in;
    st->arr_out[0] = st->arr_in[0];
    st->arr_out[1] = st->arr_in[1];
}

static fmi3Status step(Instance *c, fmi3Float64 t, fmi3Float64 h) {
    (void)c, (void)t, (void)h;
    return fmi3OK;
}

const Model MODEL = {
    .token = "{8e4c2a17-5b3d-4f6e-9a1c-7d2b0e5f3a68}",
    .state_size = sizeof(State),
    .variables = VARIABLES,
    .n_variables = sizeof VARIABLES / sizeof VARIABLES[0],
    .start = start,
    .outputs = outputs,
    .step = step,
};
