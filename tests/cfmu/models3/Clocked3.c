/* Clocked3: a clocked counter with a periodic input clock, a triggered output clock and a
 * triggered input clock, in Co-Simulation with Event Mode (FMI 3.0 2.2.8 "Clocks").
 *
 * - `tick` (input, periodic: intervalDecimal 0.2 s, shiftDecimal 0.1 s): each tick adds 1 to
 *   `count` and samples the input `u` into `sum` (sum += u), both clocked by `tick`;
 * - `every3` (output, triggered): the FMU activates it at every `every`-th tick (parameter,
 *   3) and sets `batches` = count / every, clocked by `every3`;
 * - `trigger` (input, triggered): each activation adds 1 to `triggered`, clocked by it;
 * - `alarm` (output, triggered): raised by doStep itself at the end of every `alarm_every`-th
 *   step (parameter, 4), which returns eventHandlingNeeded; `alarms` counts it, clocked by it.
 * The clocked partitions run when fmi3SetClock activates an input clock (in Event Mode);
 * fmi3GetClock reports `every3` active once; fmi3UpdateDiscreteStates deactivates every
 * clock (fmi3.c). Between ticks a clocked variable keeps the value of its last tick. doStep
 * only counts steps (the model has no continuous part). */
#include <stddef.h>

#include "cfmu3.h"

enum { VR_TICK = 1, VR_EVERY3, VR_TRIGGER, VR_U, VR_COUNT, VR_SUM, VR_BATCHES, VR_TRIGGERED, VR_EVERY, VR_ALARM,
       VR_ALARMS, VR_ALARM_EVERY };
enum { K_TICK, K_EVERY3, K_TRIGGER, K_ALARM }; /* indices in CLOCKS */

typedef struct {
    fmi3Float64 u, sum;
    fmi3Int32 count, batches, triggered, every, alarms, alarm_every;
    fmi3Int32 steps; /* doSteps taken (not a variable) */
} State;

static void start(void *p) {
    *(State *)p = (State){.u = 1.0, .sum = 0.0, .count = 0, .batches = 0, .triggered = 0, .every = 3, .alarms = 0,
                         .alarm_every = 4, .steps = 0};
}

static const Variable VARIABLES[] = {
    {VR_U, TFloat64, 1, offsetof(State, u), SetAlways},
    {VR_COUNT, TInt32, 1, offsetof(State, count), SetNever},
    {VR_SUM, TFloat64, 1, offsetof(State, sum), SetNever},
    {VR_BATCHES, TInt32, 1, offsetof(State, batches), SetNever},
    {VR_TRIGGERED, TInt32, 1, offsetof(State, triggered), SetNever},
    {VR_EVERY, TInt32, 1, offsetof(State, every), SetInit},
    {VR_ALARMS, TInt32, 1, offsetof(State, alarms), SetNever},
    {VR_ALARM_EVERY, TInt32, 1, offsetof(State, alarm_every), SetInit},
};

static const Clock CLOCKS[] = {
    [K_TICK] = {VR_TICK, fmi3False, 0.2, 0.1},
    [K_EVERY3] = {VR_EVERY3, fmi3True, 0, 0},
    [K_TRIGGER] = {VR_TRIGGER, fmi3False, 0, 0},
    [K_ALARM] = {VR_ALARM, fmi3True, 0, 0},
};

static const char *invalid(const void *p) {
    const State *s = p;
    return s->every > 0 && s->alarm_every > 0 ? NULL : "every and alarm_every must be > 0";
}

static void tick(Instance *c, size_t k) {
    State *s = c->state;
    if (k == K_TICK) {
        s->count++;
        s->sum += s->u;
        if (s->count % s->every == 0) {
            s->batches = s->count / s->every;
            c->clock_active[K_EVERY3] = fmi3ClockActive;
        }
    } else if (k == K_TRIGGER) {
        s->triggered++;
    }
}

static fmi3Status step(Instance *c, fmi3Float64 t, fmi3Float64 h) {
    (void)t, (void)h;
    State *s = c->state;
    if (++s->steps % s->alarm_every == 0 && c->event_mode_used) { /* an output clock of the FMU's own */
        s->alarms++;
        c->clock_active[K_ALARM] = fmi3ClockActive;
        c->event_needed = fmi3True;
    }
    return fmi3OK;
}

static void update(Instance *c, fmi3Boolean *again, fmi3Boolean *defined, fmi3Float64 *next) {
    (void)c;
    *again = *defined = fmi3False;
    *next = 0;
}

const Model MODEL = {
    .token = "{5b0e7c3a-9d21-4f68-b3c4-7a1e2d9f0c56}",
    .state_size = sizeof(State),
    .variables = VARIABLES,
    .n_variables = sizeof VARIABLES / sizeof VARIABLES[0],
    .start = start,
    .invalid = invalid,
    .step = step,
    .update = update,
    .clocks = CLOCKS,
    .n_clocks = sizeof CLOCKS / sizeof CLOCKS[0],
    .tick = tick,
};
