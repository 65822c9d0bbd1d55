/* Stop3: an Int32 output `count`, +1 per fmi3DoStep, that ends the simulation itself.
 *
 * The step that reaches the parameter t_end (t + h >= t_end, up to 1e-9 h) is taken
 * (count + 1) and fmi3DoStep returns fmi3OK with *terminateSimulation = fmi3True and
 * *lastSuccessfulTime = t + h -- the FMI 3.0 way for a slave to say "I am done" (FMI 2.0's
 * Counter returns fmi2Discard instead). A further fmi3DoStep is fmi3Error. With the Boolean
 * parameter `fail` true that step instead returns fmi3Error (count unchanged) after a log
 * line: a model that breaks down. */
#include <stddef.h>

#include "cfmu3.h"

enum { VR_COUNT = 1, VR_T_END, VR_FAIL };

typedef struct {
    fmi3Int32 count;
    fmi3Float64 t_end;
    fmi3Boolean fail;
} State;

static void start(void *s) { *(State *)s = (State){.count = 0, .t_end = 1.0, .fail = fmi3False}; }

static const Variable VARIABLES[] = {
    {VR_COUNT, TInt32, 1, offsetof(State, count), SetInit}, /* initial="exact" */
    {VR_T_END, TFloat64, 1, offsetof(State, t_end), SetInit},
    {VR_FAIL, TBoolean, 1, offsetof(State, fail), SetInit},
};

static fmi3Status step(Instance *c, fmi3Float64 t, fmi3Float64 h) {
    State *s = c->state;
    if (t + h + 1e-9 * h < s->t_end) {
        s->count++;
        return fmi3OK;
    }
    if (s->fail) {
        cfmu_log(c, fmi3Error, "logStatusError", "fmi3DoStep: t_end = %g reached at t = %g with fail = true",
                 s->t_end, t + h);
        return fmi3Error;
    }
    s->count++;
    c->terminated = fmi3True;
    cfmu_log(c, fmi3OK, "logEvents", "t_end = %g reached at t = %g: the simulation ends", s->t_end, t + h);
    return fmi3OK;
}

const Model MODEL = {
    .token = "{9e6b3d18-4a2c-4b7e-9f05-6c8d1a2b3e94}",
    .state_size = sizeof(State),
    .variables = VARIABLES,
    .n_variables = sizeof VARIABLES / sizeof VARIABLES[0],
    .start = start,
    .step = step,
};
