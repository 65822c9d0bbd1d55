/* Quit (Model Exchange only): x' = 1 from 0 (x is the time), ending the simulation itself at
 * t_end. `how` 1: a time event at t_end whose fmi2NewDiscreteStates sets terminateSimulation;
 * `how` 2: fmi2CompletedIntegratorStep sets terminateSimulation once x >= t_end (at the end of
 * the host's integration interval); `how` 3: fmi2CompletedIntegratorStep asks for Event Mode
 * once x >= t_end (a step event) and that event's fmi2NewDiscreteStates ends it. */
#include "cfmu.h"

enum { VR_X = 1, VR_DER_X, VR_T_END, VR_HOW, VR_STEP_EVENTS };

typedef struct {
    fmi2Real x, t_end;
    fmi2Integer how, step_events;
} State;

static void start(void *s) { *(State *)s = (State){.x = 0.0, .t_end = 0.55, .how = 1}; }

static VarStatus get_real(const void *s, fmi2ValueReference vr, fmi2Real *value) {
    const State *st = s;
    switch (vr) {
    case VR_X: *value = st->x; return VarOK;
    case VR_DER_X: *value = 1.0; return VarOK;
    case VR_T_END: *value = st->t_end; return VarOK;
    default: return VarUnknown;
    }
}

static VarStatus set_real(void *s, fmi2ValueReference vr, fmi2Real value, int initializing) {
    if (vr != VR_T_END) return vr == VR_X || vr == VR_DER_X ? VarNotSettable : VarUnknown;
    if (!initializing) return VarNotSettable;
    ((State *)s)->t_end = value;
    return VarOK;
}

static VarStatus get_integer(const void *s, fmi2ValueReference vr, fmi2Integer *value) {
    const State *st = s;
    if (vr == VR_HOW) *value = st->how;
    else if (vr == VR_STEP_EVENTS) *value = st->step_events;
    else return VarUnknown;
    return VarOK;
}

static VarStatus set_integer(void *s, fmi2ValueReference vr, fmi2Integer value, int initializing) {
    if (vr != VR_HOW) return vr == VR_STEP_EVENTS ? VarNotSettable : VarUnknown;
    if (!initializing) return VarNotSettable;
    if (value < 1 || value > 3) return VarOutOfRange;
    ((State *)s)->how = value;
    return VarOK;
}

static void get_x(const void *s, fmi2Real x[]) { x[0] = ((const State *)s)->x; }

static void set_x(void *s, const fmi2Real x[]) { ((State *)s)->x = x[0]; }

static void get_dx(const void *s, fmi2Real t, fmi2Real dx[]) {
    (void)s, (void)t;
    dx[0] = 1.0;
}

static void event(Instance *c, fmi2EventInfo *info) {
    State *s = c->state;
    if (s->how == 1) {
        if (c->time >= s->t_end) {
            info->terminateSimulation = fmi2True;
            cfmu_log(c, fmi2OK, "logEvents", "t_end reached: the simulation ends");
        } else {
            info->nextEventTimeDefined = fmi2True;
            info->nextEventTime = s->t_end;
        }
    } else if (s->how == 3 && s->x >= s->t_end) {
        info->terminateSimulation = fmi2True;
    }
}

static void completed_step(Instance *c, fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation) {
    State *s = c->state;
    if (s->x < s->t_end) return;
    if (s->how == 2) *terminateSimulation = fmi2True;
    if (s->how == 3) {
        *enterEventMode = fmi2True;
        s->step_events++;
    }
}

const Model MODEL = {
    .guid = "{b0a1c2d3-0e4f-4a5b-8c6d-7e8f9a0b1c05}",
    .state_size = sizeof(State),
    .model_exchange = fmi2True,
    .nx = 1,
    .start = start,
    .get_real = get_real,
    .set_real = set_real,
    .get_integer = get_integer,
    .set_integer = set_integer,
    .get_x = get_x,
    .set_x = set_x,
    .get_dx = get_dx,
    .event = event,
    .completed_step = completed_step,
};
