/* Model Exchange in compiled code (included by _kernel.c, so one extension module).
 *
 * orchestrator/me.py's _ModelExchange.do_step, CVode and FixedStep are the Python reference of
 * what is here: one macro step t -> t + h of an ME FMU (FMI 2.0 or 3.0) with the whole event
 * loop (time, state and step events, the discrete-state iteration, the integrator's restart),
 * the integrator's calls (CVODE from fmpy's SUNDIALS libraries, or Euler / RK4) and the FMU's
 * function pointers, without a Python frame. The arithmetic is the Python code's expression by
 * expression (-ffp-contract=off), so both give the same results bit for bit
 * (tests/test_model_exchange.py holds them to it).
 *
 * The state of an instance is an MeStep that me.py lays out with ctypes (_MeStep) and owns;
 * CVODE's objects are made by me.py (through fmpy's ctypes bindings), their function addresses
 * given here. Python calls me_step(address, t, h) once per macro step; the compiled kernel calls
 * the same step through me_do_step2 / me_do_step3, which have fmi2DoStep's / fmi3DoStep's
 * signatures, found from the FMU's instance pointer in a small registry (kernel.py registers an
 * ME component when it builds a kernel). A fault is recorded in the MeStep (which call, its
 * status and time) for me.py to raise as the Python code does. */

typedef fmi2Status (*MeSetTimeFn)(fmi2Component, double);
typedef fmi2Status (*MeSetArrayFn)(fmi2Component, const double *, size_t);
typedef fmi2Status (*MeGetArrayFn)(fmi2Component, double *, size_t);
typedef fmi2Status (*MeVoidFn)(fmi2Component);
typedef struct {
    fmi2Boolean newDiscreteStatesNeeded, terminateSimulation, nominalsOfContinuousStatesChanged,
        valuesOfContinuousStatesChanged, nextEventTimeDefined;
    fmi2Real nextEventTime;
} MeEventInfo2; /* fmi2EventInfo */
typedef fmi2Status (*MeNewDiscrete2Fn)(fmi2Component, MeEventInfo2 *);
typedef fmi2Status (*MeUpdateDiscrete3Fn)(fmi2Component, bool *, bool *, bool *, bool *, bool *, double *);
typedef fmi2Status (*MeCompleted2Fn)(fmi2Component, fmi2Boolean, fmi2Boolean *, fmi2Boolean *);
typedef fmi2Status (*MeCompleted3Fn)(fmi2Component, bool, bool *, bool *);
/* SUNDIALS (the version fmpy ships, 7.x): N_Vector and void *cvode_mem are opaque pointers here */
typedef double *(*NvDataFn)(void *);
typedef int (*CVodeFn)(void *, double, void *, double *, int);
typedef int (*CVodeReInitFn)(void *, double, void *);
typedef int (*CVodeSetStopTimeFn)(void *, double);
typedef int (*CVodeSVtolerancesFn)(void *, double, void *);
enum { CV_NORMAL_ = 1, CV_TSTOP_RETURN_ = 1, CV_ROOT_RETURN_ = 2 }; /* cvode.h */

/* What the CVODE callbacks call, and the first failure (CVODE's user_data). */
typedef struct {
    fmi2Component c;
    MeSetTimeFn set_time;
    MeSetArrayFn set_x;
    MeGetArrayFn get_dx;
    MeGetArrayFn get_z;
    NvDataFn data;       /* N_VGetArrayPointer */
    size_t nx, nz;
    int status, failed;  /* the first failed call: its status, 0 set_time 1 set_x 2 get_dx 3 get_z */
} MeCvode;

/* the calls me.py names a failure by (its CALLS) */
enum { ME_SET_TIME, ME_SET_X, ME_GET_DX, ME_GET_Z, ME_GET_X, ME_NOMINALS, ME_ENTER_EVENT, ME_UPDATE, ME_ENTER_CT,
       ME_COMPLETED };
/* kinds of failure (me.py's _ModelExchange._fault_of): an FMI call over one time or a range,
 * a CVODE flag, an event iteration that never settles, a time event in the past, a solver
 * step that does not divide the communication step */
enum { MF_NONE, MF_CALL, MF_CALL_RANGE, MF_CVODE, MF_ITERATIONS, MF_PAST, MF_STEP };
enum { MC_CVODE, MC_REINIT, MC_STOP_TIME, MC_TOLERANCES }; /* the CVODE function of MF_CVODE */
enum { SOLVER_CVODE, SOLVER_EULER, SOLVER_RK4 };

typedef struct {
    MeCvode cb;  /* first: CVODE's user_data is the MeStep */
    int64_t fmi3, solver, step_events, reset_every_step;
    void *get_x, *nominals, *enter_event, *update, *enter_ct, *completed;
    /* CVODE (solver 0) */
    void *mem, *y, *abstol;
    double *py, *patol;
    void *cvode, *reinit, *set_stop, *svtol;
    double rtol, atol; /* atol NaN: rtol times each state's nominal */
    /* Euler / RK4 */
    double hs;         /* the solver step; 0: the step to the target */
    double *x, *z, *work; /* nx, nz, 5 nx + nz */
    /* the instance's state, shared with me.py */
    int64_t next_defined;
    double next_event;
    int64_t events;
    double time;
    int64_t inputs_changed;
    /* the last step's outcome: code 0 done, 1 the FMU ended at ended_at, -1 a fault */
    int64_t code, kind, call, status;
    double t1, t2, ended_at;
} MeStep;

#define ME_FAIL(m, k, which, st, a, b) \
    ((m)->kind = (k), (m)->call = (which), (m)->status = (st), (m)->t1 = (a), (m)->t2 = (b), -1)
#define ME_CALL(m, expr, which, t) \
    do { fmi2Status st_ = (expr); if (st_ > fmi2Warning) return ME_FAIL(m, MF_CALL, which, st_, t, 0.0); } while (0)

static int me_cvode_rhs(double t, void *y, void *ydot, void *user_data)
{
    MeCvode *m = user_data;
    fmi2Status st;
    double *dx = m->data(ydot);
    if ((st = m->set_time(m->c, t)) > fmi2Warning) return m->status = st, m->failed = 0, -1;
    if (m->nx == 0) {
        dx[0] = 0.0; /* the dummy state of an FMU without states */
        return 0;
    }
    if ((st = m->set_x(m->c, m->data(y), m->nx)) > fmi2Warning) return m->status = st, m->failed = 1, -1;
    if ((st = m->get_dx(m->c, dx, m->nx)) > fmi2Warning) return m->status = st, m->failed = 2, -1;
    return 0;
}

static int me_cvode_roots(double t, void *y, double *gout, void *user_data)
{
    MeCvode *m = user_data;
    fmi2Status st;
    if ((st = m->set_time(m->c, t)) > fmi2Warning) return m->status = st, m->failed = 0, -1;
    if (m->nx && (st = m->set_x(m->c, m->data(y), m->nx)) > fmi2Warning) return m->status = st, m->failed = 1, -1;
    if (m->nz && (st = m->get_z(m->c, gout, m->nz)) > fmi2Warning) return m->status = st, m->failed = 3, -1;
    return 0;
}

/* ------------------------------------------------------------------ Euler / RK4 (FixedStep) */

/* the derivatives at (t, x): set time, set states, get derivatives; *failed names a failure */
static fmi2Status me_f(MeStep *m, double t, const double *x, double *dx, int64_t *failed)
{
    fmi2Status st;
    if ((st = m->cb.set_time(m->cb.c, t)) > fmi2Warning) return *failed = ME_SET_TIME, st;
    if (m->cb.nx && (st = m->cb.set_x(m->cb.c, x, m->cb.nx)) > fmi2Warning) return *failed = ME_SET_X, st;
    if (m->cb.nx && (st = m->cb.get_dx(m->cb.c, dx, m->cb.nx)) > fmi2Warning) return *failed = ME_GET_DX, st;
    return fmi2OK;
}

/* FixedStep.advance: n steps from t towards target (the FMU's states are read first); stops
 * after the step where an event indicator changed sign. 0, or -1 on a fault. */
static int me_fixed_advance(MeStep *m, double t, double target, int time_event, int *event, double *reached)
{
    const size_t nx = m->cb.nx, nz = m->cb.nz;
    const double hs = m->hs != 0.0 ? m->hs : target - t;
    const double span = target - t;
    double n_real = nearbyint(span / hs); /* Python's round(): half to even, as nearbyint by default */
    long long n = n_real < 1 ? 1 : (long long)n_real;
    if (m->hs != 0.0 && !time_event && fabs((double)n * hs - span) > 1e-9 * (hs > span ? hs : span))
        return ME_FAIL(m, MF_STEP, 0, 0, span, hs);
    double *x = m->x, *z = m->z, *w = m->work;
    double *k1 = w, *k2 = w + nx, *k3 = w + 2 * nx, *k4 = w + 3 * nx, *xs = w + 4 * nx, *znew = w + 5 * nx;
    if (nx) ME_CALL(m, ((MeGetArrayFn)m->get_x)(m->cb.c, x, nx), ME_GET_X, t);
    double now = t;
    fmi2Status st;
    int64_t failed = 0;
    *event = 0;
    for (long long j = 0; j < n && !*event; j++) {
        double next = j == n - 1 ? target : t + (double)(j + 1) * hs;
        double dt = next - now;
        if (m->solver == SOLVER_RK4) {
            if ((st = me_f(m, now, x, k1, &failed)) > fmi2Warning) return ME_FAIL(m, MF_CALL, failed, st, now, 0.0);
            for (size_t i = 0; i < nx; i++) xs[i] = x[i] + dt / 2 * k1[i];
            if ((st = me_f(m, now + dt / 2, xs, k2, &failed)) > fmi2Warning) return ME_FAIL(m, MF_CALL, failed, st, now, 0.0);
            for (size_t i = 0; i < nx; i++) xs[i] = x[i] + dt / 2 * k2[i];
            if ((st = me_f(m, now + dt / 2, xs, k3, &failed)) > fmi2Warning) return ME_FAIL(m, MF_CALL, failed, st, now, 0.0);
            for (size_t i = 0; i < nx; i++) xs[i] = x[i] + dt * k3[i];
            if ((st = me_f(m, now + dt, xs, k4, &failed)) > fmi2Warning) return ME_FAIL(m, MF_CALL, failed, st, now, 0.0);
            for (size_t i = 0; i < nx; i++) x[i] = x[i] + dt / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
        } else {
            if (nx) ME_CALL(m, m->cb.get_dx(m->cb.c, k1, nx), ME_GET_DX, now);
            for (size_t i = 0; i < nx; i++) x[i] = x[i] + dt * k1[i];
        }
        now = next;
        ME_CALL(m, m->cb.set_time(m->cb.c, now), ME_SET_TIME, now);
        if (nx) ME_CALL(m, m->cb.set_x(m->cb.c, x, nx), ME_SET_X, now);
        if (nz) {
            ME_CALL(m, m->cb.get_z(m->cb.c, znew, nz), ME_GET_Z, now);
            for (size_t i = 0; i < nz; i++) {
                *event |= (z[i] < 0 && znew[i] >= 0) || (z[i] > 0 && znew[i] <= 0);
                z[i] = znew[i];
            }
        }
    }
    *reached = now;
    return 0;
}

/* ------------------------------------------------------------------------------ CVODE */

/* CVode.reset: y and abstol from the FMU's states and nominals, CVodeReInit, the tolerances
 * (the nominals may have changed), CVODE's stop time at the next time event. */
static int me_cvode_reset(MeStep *m, double t)
{
    const size_t nx = m->cb.nx;
    int flag;
    if (nx) {
        ME_CALL(m, ((MeGetArrayFn)m->get_x)(m->cb.c, m->py, nx), ME_GET_X, t);
        if (isnan(m->atol)) {
            ME_CALL(m, ((MeGetArrayFn)m->nominals)(m->cb.c, m->patol, nx), ME_NOMINALS, t);
            for (size_t i = 0; i < nx; i++) m->patol[i] = m->patol[i] * m->rtol;
        } else {
            for (size_t i = 0; i < nx; i++) m->patol[i] = m->atol;
        }
    } else {
        m->py[0] = 1.0;
        m->patol[0] = isnan(m->atol) ? m->rtol : m->atol;
    }
    if ((flag = ((CVodeReInitFn)m->reinit)(m->mem, t, m->y)) < 0) return ME_FAIL(m, MF_CVODE, MC_REINIT, flag, t, 0.0);
    if ((flag = ((CVodeSVtolerancesFn)m->svtol)(m->mem, m->rtol, m->abstol)) < 0)
        return ME_FAIL(m, MF_CVODE, MC_TOLERANCES, flag, t, 0.0);
    if (m->next_defined && (flag = ((CVodeSetStopTimeFn)m->set_stop)(m->mem, m->next_event)) < 0)
        return ME_FAIL(m, MF_CVODE, MC_STOP_TIME, flag, t, 0.0);
    return 0;
}

/* CVode.advance: CVODE from t to target (interpolated there), stopping at a root; the FMU's
 * time and states are set to the point reached. */
static int me_cvode_advance(MeStep *m, double t, double target, int *event, double *reached)
{
    double tret = 0.0;
    int flag = ((CVodeFn)m->cvode)(m->mem, target, m->y, &tret, CV_NORMAL_);
    if (m->cb.failed >= 0) { /* an FMU call in the callbacks */
        int failed = m->cb.failed;
        m->cb.failed = -1;
        return ME_FAIL(m, MF_CALL_RANGE, failed, m->cb.status, t, target);
    }
    if (flag < 0) return ME_FAIL(m, MF_CVODE, MC_CVODE, flag, t, target);
    double now = tret;
    if (flag == CV_TSTOP_RETURN_ || fabs(now - target) <= 1e-14 * fmax(1.0, fabs(target))) now = target;
    ME_CALL(m, m->cb.set_time(m->cb.c, now), ME_SET_TIME, now);
    if (m->cb.nx) ME_CALL(m, m->cb.set_x(m->cb.c, m->py, m->cb.nx), ME_SET_X, now);
    *event = flag == CV_ROOT_RETURN_;
    *reached = now;
    return 0;
}

static int me_reset(MeStep *m, double t)
{
    if (m->solver == SOLVER_CVODE) return me_cvode_reset(m, t);
    if (m->cb.nz) ME_CALL(m, m->cb.get_z(m->cb.c, m->z, m->cb.nz), ME_GET_Z, t);
    return 0;
}

/* ------------------------------------------------------------------------ the event loop */

/* _event_iteration: the discrete-state iteration at t; 1 when the FMU asked to end. */
static int me_event_iteration(MeStep *m, double t)
{
    int i;
    if (m->fmi3) {
        bool again = false, terminate = false, nominals = false, values = false, defined = false;
        double next = 0.0;
        for (i = 0; i < 10000; i++) {
            ME_CALL(m, ((MeUpdateDiscrete3Fn)m->update)(m->cb.c, &again, &terminate, &nominals, &values, &defined,
                                                         &next), ME_UPDATE, t);
            if (terminate) return 1;
            if (!again) break;
        }
        if (i == 10000) return ME_FAIL(m, MF_ITERATIONS, ME_UPDATE, 0, t, 0.0);
        m->next_defined = defined;
        m->next_event = next;
    } else {
        MeEventInfo2 info = {0, 0, 0, 0, 0, 0.0};
        for (i = 0; i < 10000; i++) {
            info.newDiscreteStatesNeeded = 0;
            ME_CALL(m, ((MeNewDiscrete2Fn)m->update)(m->cb.c, &info), ME_UPDATE, t);
            if (info.terminateSimulation) return 1;
            if (!info.newDiscreteStatesNeeded) break;
        }
        if (i == 10000) return ME_FAIL(m, MF_ITERATIONS, ME_UPDATE, 0, t, 0.0);
        m->next_defined = info.nextEventTimeDefined != 0;
        m->next_event = info.nextEventTime;
    }
    if (m->next_defined && m->next_event < t) return ME_FAIL(m, MF_PAST, ME_UPDATE, 0, t, m->next_event);
    return 0;
}

/* _ModelExchange.do_step: t -> t + h with the inputs held; sets m->code (0 done, 1 the FMU
 * ended at m->ended_at, -1 a fault: kind, call, status, t1, t2) and returns it. */
static int me_step_run(MeStep *m, double t, double h)
{
    const double end = t + h;
    m->kind = MF_NONE;
    if (m->inputs_changed || m->reset_every_step) { /* the right-hand side may jump with the inputs */
        m->inputs_changed = 0;
        if (me_reset(m, t) < 0) return -1;
    }
    double now = t;
    for (;;) {
        double target = end;
        int time_event = 0, state_event = 0, step_event = 0;
        if (m->next_defined && m->next_event <= end + 1e-12 * fmax(1.0, fabs(end))) {
            target = m->next_event;
            time_event = 1;
        }
        double from = now;
        if (m->solver == SOLVER_CVODE) {
            if (me_cvode_advance(m, from, target, &state_event, &now) < 0) return -1;
        } else if (me_fixed_advance(m, from, target, time_event, &state_event, &now) < 0) {
            return -1;
        }
        m->time = now;
        time_event = time_event && now >= target;
        if (m->step_events) {
            int terminate;
            if (m->fmi3) {
                bool enter = false, term = false;
                ME_CALL(m, ((MeCompleted3Fn)m->completed)(m->cb.c, true, &enter, &term), ME_COMPLETED, now);
                step_event = enter, terminate = term;
            } else {
                fmi2Boolean enter = 0, term = 0;
                ME_CALL(m, ((MeCompleted2Fn)m->completed)(m->cb.c, 1, &enter, &term), ME_COMPLETED, now);
                step_event = enter != 0, terminate = term != 0;
            }
            if (terminate) {
                m->ended_at = now;
                return 1;
            }
        }
        if (state_event || time_event || step_event) {
            m->events++;
            ME_CALL(m, ((MeVoidFn)m->enter_event)(m->cb.c), ME_ENTER_EVENT, now);
            int r = me_event_iteration(m, now);
            if (r < 0) return -1;
            if (r == 1) {
                m->ended_at = now;
                return 1;
            }
            ME_CALL(m, ((MeVoidFn)m->enter_ct)(m->cb.c), ME_ENTER_CT, now);
            if (me_reset(m, now) < 0) return -1;
        }
        if (now >= end) return 0;
    }
}

static int me_step_c(MeStep *m, double t, double h)
{
    return (int)(m->code = me_step_run(m, t, h));
}

/* -------------------------------------------------- the compiled kernel's view: a doStep */

/* Written under the GIL, read by kernels stepping without it (campaign threads): an entry's m
 * is stored before its c (release / acquire), so a reader that finds c sees its m. */
#define ME_REGISTRY 256
static struct { void *c; MeStep *m; } me_registry[ME_REGISTRY];

static MeStep *me_lookup(void *c)
{
    if (c == NULL) return NULL;
    for (int i = 0; i < ME_REGISTRY; i++)
        if (__atomic_load_n(&me_registry[i].c, __ATOMIC_ACQUIRE) == c)
            return __atomic_load_n(&me_registry[i].m, __ATOMIC_ACQUIRE);
    return NULL;
}

/* fmi2DoStep's signature: fmi2OK after the step; fmi2Discard when the FMU ended (the kernel
 * then asks me_bool_status2 / me_real_status2: terminated, at t + h: the macro step finishes
 * and the run stops, as the Python loop does with ended_at), fmi2Error on a fault (me.py names it). */
static fmi2Status me_do_step2(fmi2Component c, double t, double h, fmi2Boolean no_set_prior)
{
    (void)no_set_prior;
    MeStep *m = me_lookup(c);
    if (m == NULL) return 4; /* fmi2Fatal: not registered */
    int r = me_step_c(m, t, h);
    if (r == 0) return fmi2OK;
    if (r == 1) {
        m->t1 = t + h;
        return fmi2Discard;
    }
    return m->status > 3 ? 4 : 3;
}

static fmi2Status me_bool_status2(fmi2Component c, int kind, fmi2Boolean *value)
{
    MeStep *m = me_lookup(c);
    if (m == NULL || kind != fmi2Terminated) return 3;
    *value = m->code == 1;
    return fmi2OK;
}

static fmi2Status me_real_status2(fmi2Component c, int kind, fmi2Real *value)
{
    MeStep *m = me_lookup(c);
    if (m == NULL || kind != fmi2LastSuccessfulTime || m->code != 1) return 3;
    *value = m->t1; /* the macro step's end: it is finished */
    return fmi2OK;
}

static fmi3Status me_do_step3(fmi3Instance c, double t, double h, fmi3Boolean no_set_prior, fmi3Boolean *event,
                              fmi3Boolean *terminate, fmi3Boolean *early, double *last)
{
    (void)no_set_prior;
    MeStep *m = me_lookup(c);
    *event = *terminate = *early = false;
    *last = t + h;
    if (m == NULL) return 4;
    int r = me_step_c(m, t, h);
    if (r == 0) return fmi2OK;
    if (r == 1) {
        *terminate = true; /* completed: the run stops after the macro step */
        return fmi2OK;
    }
    return m->status > 3 ? 4 : 3;
}

/* ------------------------------------------------------------------------ Python API */

static PyObject *me_step(PyObject *mod, PyObject *args)
{
    (void)mod;
    unsigned long long address;
    double t, h;
    if (!PyArg_ParseTuple(args, "Kdd", &address, &t, &h)) return NULL;
    return PyLong_FromLong(me_step_c((MeStep *)(uintptr_t)address, t, h));
}

static PyObject *me_register(PyObject *mod, PyObject *args)
{
    (void)mod;
    unsigned long long c, address;
    if (!PyArg_ParseTuple(args, "KK", &c, &address)) return NULL;
    int free_slot = -1;
    for (int i = 0; i < ME_REGISTRY; i++) {
        if (me_registry[i].c == (void *)(uintptr_t)c) {
            if (address == 0) __atomic_store_n(&me_registry[i].c, NULL, __ATOMIC_RELEASE);
            __atomic_store_n(&me_registry[i].m, (MeStep *)(uintptr_t)address, __ATOMIC_RELEASE);
            Py_RETURN_NONE;
        }
        if (free_slot < 0 && me_registry[i].c == NULL) free_slot = i;
    }
    if (address == 0) Py_RETURN_NONE;
    if (free_slot < 0) {
        PyErr_SetString(PyExc_RuntimeError, "more than 256 Model Exchange instances in the compiled kernel");
        return NULL;
    }
    __atomic_store_n(&me_registry[free_slot].m, (MeStep *)(uintptr_t)address, __ATOMIC_RELEASE);
    __atomic_store_n(&me_registry[free_slot].c, (void *)(uintptr_t)c, __ATOMIC_RELEASE);
    Py_RETURN_NONE;
}

static PyObject *me_addresses(PyObject *mod, PyObject *args)
{
    (void)mod, (void)args;
    return Py_BuildValue("{s:K,s:K,s:K,s:K,s:K,s:K,s:n}",
                         "rhs", (unsigned long long)(uintptr_t)me_cvode_rhs,
                         "roots", (unsigned long long)(uintptr_t)me_cvode_roots,
                         "do_step2", (unsigned long long)(uintptr_t)me_do_step2,
                         "boolean_status2", (unsigned long long)(uintptr_t)me_bool_status2,
                         "real_status2", (unsigned long long)(uintptr_t)me_real_status2,
                         "do_step3", (unsigned long long)(uintptr_t)me_do_step3,
                         "size", (Py_ssize_t)sizeof(MeStep));
}

#define ME_METHODS                                                                                         \
    {"me_step", me_step, METH_VARARGS,                                                                     \
     "me_step(address of an MeStep, t, h) -> 0 done, 1 the FMU ended (at ended_at), -1 a fault"},         \
    {"me_register", me_register, METH_VARARGS,                                                             \
     "me_register(instance pointer, address of its MeStep, or 0 to forget it): for the compiled kernel"},  \
    {"me_addresses", me_addresses, METH_NOARGS,                                                            \
     "me_addresses() -> {name: address} of the CVODE callbacks and the doStep shims, and sizeof(MeStep)"},
