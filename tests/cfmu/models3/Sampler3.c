/* Sampler3: an integrator whose output is sampled and held at time events, hosted with or
 * without Event Mode and early return (FMI 3.0 4.2.3-4.2.5).
 *
 * x' = u (x start 0); every `period` seconds (t = period, 2 period, ...) a time event sets
 * held = x and counts it in `samples`. How the event is handled depends on the instantiation:
 * - eventModeUsed false: inside fmi3DoStep, at the event's exact time (the FMU handles its
 *   events itself);
 * - eventModeUsed true, earlyReturnAllowed false: the step runs to its end and returns
 *   eventHandlingNeeded; the sample is taken in fmi3UpdateDiscreteStates at that time (late
 *   when the event falls inside the step);
 * - eventModeUsed and earlyReturnAllowed true: the step returns early at the event time
 *   (earlyReturn, lastSuccessfulTime = the event) with eventHandlingNeeded; the sample is
 *   exact again and the importer continues the step from there.
 * fmi3UpdateDiscreteStates reports nextEventTime = the next sample time. */
#include <stddef.h>

#include "cfmu3.h"

enum { VR_U = 1, VR_X, VR_HELD, VR_SAMPLES, VR_PERIOD };

typedef struct {
    fmi3Float64 u, x, held, period;
    fmi3Int32 samples;
    fmi3Float64 now, next; /* the time x belongs to; the next sample time */
} State;

static void start(void *p) {
    *(State *)p = (State){.u = 1.0, .x = 0.0, .held = 0.0, .period = 0.25, .samples = 0, .now = 0.0, .next = -1.0};
}

static const Variable VARIABLES[] = {
    {VR_U, TFloat64, 1, offsetof(State, u), SetAlways},
    {VR_X, TFloat64, 1, offsetof(State, x), SetNever},
    {VR_HELD, TFloat64, 1, offsetof(State, held), SetNever},
    {VR_SAMPLES, TInt32, 1, offsetof(State, samples), SetNever},
    {VR_PERIOD, TFloat64, 1, offsetof(State, period), SetInit},
};

static const char *invalid(const void *p) {
    return ((const State *)p)->period > 0 ? NULL : "period must be > 0";
}

static void advance(State *s, fmi3Float64 t) {
    s->x += s->u * (t - s->now);
    s->now = t;
}

static void take_sample(State *s) {
    s->held = s->x;
    s->samples++;
    s->next += s->period;
}

static fmi3Status step(Instance *c, fmi3Float64 t, fmi3Float64 h) {
    State *s = c->state;
    const fmi3Float64 end = t + h, eps = 1e-9 * h;
    if (s->next < 0) s->next = t + s->period; /* the first step: events from here on */
    s->now = t;
    while (s->next <= end + eps) { /* an event in (t, t + h] */
        if (!c->event_mode_used) {
            advance(s, s->next);
            take_sample(s);
            continue;
        }
        c->event_needed = fmi3True;
        if (c->early_return_allowed && s->next < end - eps) {
            advance(s, s->next);
            c->stopped_at = s->next;
            return fmi3OK;
        }
        break; /* handled in Event Mode at the step's end */
    }
    advance(s, end);
    return fmi3OK;
}

static void update(Instance *c, fmi3Boolean *again, fmi3Boolean *defined, fmi3Float64 *next) {
    State *s = c->state;
    if (s->next < 0) s->next = c->time + s->period; /* Event Mode after initialization */
    while (s->next <= c->time + 1e-9 * s->period) take_sample(s);
    *again = fmi3False;
    *defined = fmi3True;
    *next = s->next;
}

const Model MODEL = {
    .token = "{c7d2a4f0-1b3e-4c59-8a6d-2e9f0b7c5d18}",
    .state_size = sizeof(State),
    .variables = VARIABLES,
    .n_variables = sizeof VARIABLES / sizeof VARIABLES[0],
    .start = start,
    .invalid = invalid,
    .step = step,
    .update = update,
};
