/* StairME (Model Exchange only, no continuous states): Integer output `counter` = 1 + floor(t),
 * stepped up by time events (nextEventTime at every whole second); Real output `last_event` is
 * the time of the last event as the FMU saw it (fmi2SetTime), so a host that stops exactly at
 * the event times reports whole numbers. */
#include <math.h>

#include "cfmu.h"

enum { VR_COUNTER = 1, VR_LAST = 2 };

typedef struct {
    fmi2Integer counter;
    fmi2Real last_event;
    int initialized;
} State;

static void start(void *s) { *(State *)s = (State){.counter = 1, .last_event = 0.0}; }

static VarStatus get_real(const void *s, fmi2ValueReference vr, fmi2Real *value) {
    if (vr != VR_LAST) return VarUnknown;
    *value = ((const State *)s)->last_event;
    return VarOK;
}

static VarStatus get_integer(const void *s, fmi2ValueReference vr, fmi2Integer *value) {
    if (vr != VR_COUNTER) return VarUnknown;
    *value = ((const State *)s)->counter;
    return VarOK;
}

static void event(Instance *c, fmi2EventInfo *info) {
    State *s = c->state;
    if (s->initialized) { /* a time event (the first call is the initial event iteration) */
        s->counter++;
        s->last_event = c->time;
    }
    s->initialized = 1;
    info->nextEventTimeDefined = fmi2True;
    info->nextEventTime = floor(c->time + 1e-9) + 1.0;
}

const Model MODEL = {
    .guid = "{b0a1c2d3-0e4f-4a5b-8c6d-7e8f9a0b1c04}",
    .state_size = sizeof(State),
    .model_exchange = fmi2True,
    .start = start,
    .get_real = get_real,
    .get_integer = get_integer,
    .event = event,
};
