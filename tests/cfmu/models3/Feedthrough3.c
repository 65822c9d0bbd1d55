/* Feedthrough3: one input and one output of every FMI 3.0 variable type, each output a copy
 * of its input (declared direct dependencies; visible right after fmi3Set*).
 *
 * Float32, Float64, Int8 .. UInt64, Boolean, String, Binary and an Enumeration (its values
 * travel through fmi3GetInt64 / fmi3SetInt64, as FMI 3.0 prescribes: there is no
 * fmi3GetEnumeration). The Int64 and UInt64 inputs start beyond 2^53 (9007199254740993 and
 * 18000000000000000000), where a float64 round trip changes them. The Float64 output has an
 * <Alias> `f64_alias` (FMI 3.0 puts aliases inside the variable they alias).
 *
 * Compiled with NUMBERS_ONLY (models3/Typed3.c) it is Typed3: the types a float64 holds exactly
 * (no String, Binary, Int64, UInt64); with NO_TEXT (models3/Numbers3.c) Numbers3: every numeric
 * type, Int64 and UInt64 included (no String, Binary), all of which the compiled kernel carries. */
#include <stddef.h>
#include <string.h>

#include "cfmu3.h"

enum {
    VR_F32 = 1, VR_F64, VR_I8, VR_U8, VR_I16, VR_U16, VR_I32, VR_U32, VR_I64, VR_U64, VR_BOOL, VR_STR, VR_BIN,
    VR_ENUM, VR_OUT = 100 /* output vr = VR_OUT + input vr */
};

typedef struct {
    fmi3Float32 f32, f32_out;
    fmi3Float64 f64, f64_out;
    fmi3Int8 i8, i8_out;
    fmi3UInt8 u8, u8_out;
    fmi3Int16 i16, i16_out;
    fmi3UInt16 u16, u16_out;
    fmi3Int32 i32, i32_out;
    fmi3UInt32 u32, u32_out;
    fmi3Int64 i64, i64_out;
    fmi3UInt64 u64, u64_out;
    fmi3Boolean b, b_out;
    char str[CFMU_STRING_MAX], str_out[CFMU_STRING_MAX];
    CfmuBinary bin, bin_out;
    fmi3Int64 e, e_out;
} State;

static void start(void *p) {
    State *s = p;
    memset(s, 0, sizeof *s);
    s->f32 = 0.5f;
    s->f64 = 1.5;
    s->i8 = -8;
    s->u8 = 200;
    s->i16 = -16000;
    s->u16 = 60000;
    s->i32 = -2000000000;
    s->u32 = 4000000000u;
    s->i64 = 9007199254740993LL;
    s->u64 = 18000000000000000000ULL;
    s->b = fmi3True;
    strcpy(s->str, "abc");
    s->bin = (CfmuBinary){.size = 3, .data = {0x00, 0xff, 0x10}};
    s->e = 2;
}

static void outputs(void *p) {
    State *s = p;
    s->f32_out = s->f32;
    s->f64_out = s->f64;
    s->i8_out = s->i8;
    s->u8_out = s->u8;
    s->i16_out = s->i16;
    s->u16_out = s->u16;
    s->i32_out = s->i32;
    s->u32_out = s->u32;
    s->i64_out = s->i64;
    s->u64_out = s->u64;
    s->b_out = s->b;
    strcpy(s->str_out, s->str);
    s->bin_out = s->bin;
    s->e_out = s->e;
}

#define PAIR(VR, T, field)                                                                      \
    {VR, T, 1, offsetof(State, field), SetAlways}, {VR_OUT + VR, T, 1, offsetof(State, field##_out), SetNever}

static const Variable VARIABLES[] = {
    PAIR(VR_F32, TFloat32, f32), PAIR(VR_F64, TFloat64, f64), PAIR(VR_I8, TInt8, i8),
    PAIR(VR_U8, TUInt8, u8),     PAIR(VR_I16, TInt16, i16),   PAIR(VR_U16, TUInt16, u16),
    PAIR(VR_I32, TInt32, i32),   PAIR(VR_U32, TUInt32, u32),  PAIR(VR_BOOL, TBoolean, b),
    PAIR(VR_ENUM, TInt64, e),
#ifndef NUMBERS_ONLY
    PAIR(VR_I64, TInt64, i64),   PAIR(VR_U64, TUInt64, u64),
#endif
#if !defined(NUMBERS_ONLY) && !defined(NO_TEXT)
    PAIR(VR_STR, TString, str),  PAIR(VR_BIN, TBinary, bin),
#endif
};

static fmi3Status step(Instance *c, fmi3Float64 t, fmi3Float64 h) {
    (void)c, (void)t, (void)h; /* no state: the outputs follow the inputs */
    return fmi3OK;
}

const Model MODEL = {
#ifdef NUMBERS_ONLY
    .token = "{8a41d2c6-5e3f-4b07-9c18-7f2e6d0b4a93}",
#elif defined(NO_TEXT)
    .token = "{c6e1f0a2-93b4-4d5e-8f7a-2b1c0d9e4f36}",
#else
    .token = "{3f2a9c4e-7d1b-4e8a-b6c5-0d9e8f7a6b51}",
#endif
    .state_size = sizeof(State),
    .variables = VARIABLES,
    .n_variables = sizeof VARIABLES / sizeof VARIABLES[0],
    .start = start,
    .outputs = outputs,
    .step = step,
};
