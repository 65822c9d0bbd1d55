/* Stair: an Integer output `counter` that steps up by one every second and ends the
 * simulation itself at t_end, inside a communication step.
 *
 * counter(t) = 1 + floor(t) (up to 1e-9 s). The fmi2DoStep whose interval reaches t_end
 * (t + h >= t_end) integrates up to t_end, sets counter to its value there and returns
 * fmi2Discard with fmi2GetBooleanStatus(fmi2Terminated) true and
 * fmi2GetRealStatus(fmi2LastSuccessfulTime) = t_end -- as the Modelica Reference-FMUs' Stair
 * does: the outputs at t_end are valid, so a master records that last sample (FMPy does).
 */
#include <math.h>

#include "cfmu.h"

enum { VR_COUNTER = 1, VR_T_END = 2 };

typedef struct {
    fmi2Integer counter;
    fmi2Real t_end;
} State;

static void start(void *s) { *(State *)s = (State){.counter = 1, .t_end = 9.0}; }

static VarStatus get_real(const void *s, fmi2ValueReference vr, fmi2Real *value) {
    if (vr != VR_T_END) return VarUnknown;
    *value = ((const State *)s)->t_end;
    return VarOK;
}

static VarStatus set_real(void *s, fmi2ValueReference vr, fmi2Real value, int initializing) {
    if (vr != VR_T_END) return VarUnknown;
    if (!initializing) return VarNotSettable;
    ((State *)s)->t_end = value;
    return VarOK;
}

static VarStatus get_integer(const void *s, fmi2ValueReference vr, fmi2Integer *value) {
    if (vr != VR_COUNTER) return VarUnknown;
    *value = ((const State *)s)->counter;
    return VarOK;
}

static fmi2Status step(Instance *c, fmi2Real t, fmi2Real h) {
    State *s = c->state;
    fmi2Real end = t + h;
    if (end + 1e-9 >= s->t_end) { /* the end falls inside this step (or on its end) */
        s->counter = 1 + (fmi2Integer)floor(s->t_end + 1e-9);
        c->time = s->t_end;
        c->terminated = fmi2True;
        cfmu_log(c, fmi2Discard, "logEvents", "t_end = %g reached: the simulation ends", s->t_end);
        return fmi2Discard;
    }
    s->counter = 1 + (fmi2Integer)floor(end + 1e-9);
    return fmi2OK;
}

const Model MODEL = {
    .guid = "{5b1d7e42-9c3a-4f61-8e2d-a4c7b90f1e36}",
    .state_size = sizeof(State),
    .start = start,
    .get_real = get_real,
    .set_real = set_real,
    .get_integer = get_integer,
    .step = step,
};
