/* The FMI 2.0 layer: FMU states (fmi2GetFMUstate ... fmi2DeSerializeFMUstate), serialized blobs validated
 * on restore like any input. */
#include "fmi2.h"


/* what a state the FMU can reach may hold: fmu_slave._STATE_BOUNDS (0: rudder_max). A Model Exchange
   integrator overshoots the rudder and shaft limits by a little (CVode: 2e-5 relative), hence the 1 %.
   An integrator's trial state (trial: what fmi2SetContinuousStates accepts) may pass the model's domain
   (capsize, Fn 0.6) on the way to a step that fmi2CompletedIntegratorStep then ends with terminateSimulation:
   u, v and phi are held only to ten times their bounds there (no integrator gets that far). The one place
   of these numbers: fmi2SetContinuousStates and the restore of an FMU state both ask here. */
static const double STATE_BOUNDS[N_STATES] = {25.0, 25.0, 2.0, 1e9, 1e9, 1e7, 5.0, SHIP_PI / 2, 0.0, 160.0};

double ship_state_bound(int i, double rudder_max, int trial) {
    double b = STATE_BOUNDS[i] > 0.0 ? STATE_BOUNDS[i] : rudder_max;
    b = (i == 8 || i == 9) ? b * 1.01 : b * (1.0 + 1e-9);
    return trial && (i == 0 || i == 1 || i == 7) ? b * 10.0 : b;
}

/* ------------------------------------------------------------------------------ FMU state */

/* Layout (version 5, little-endian): magic "SHIPFMUN", u32 version, u32 total size, char guid[40],
   u32 N_VARIABLES, f64 values[N_VARIABLES], f64 time, f64 stop time, i32 machine state, i32 interface
   (the fmi2Type of the instance that took it), i32 failed,
   char msg[1024], f64 state[10], rudder, rpm, GM, loads[4], i32 warned, f64 Fn_lin, env_inputs[4], wave_factor,
   u64 FNV-1a of all before. The free-surface factors are recomputed from Fn_lin (as the Python slave), never
   read. (Version 3 also held the current the state was relative to: gone with the current's impulse; version 4
   had no interface; version 5 no wave_factor.) */
#define BLOB_MAGIC "SHIPFMUN"
#define BLOB_VERSION 6u
#define BLOB_GUID 40
#define BLOB_SIZE (8 + 4 + 4 + BLOB_GUID + 4 + 8 * N_VARIABLES + 8 + 8 + 4 + 4 + 4 + 1024 \
                   + 8 * (N_STATES + 3 + N_LOADS) + 4 + 8 + 8 * 4 + 8 + 8)


typedef struct { unsigned char *p; size_t o; } Cursor;

static void put_u32(Cursor *c, uint32_t v) { for (int i = 0; i < 4; i++) c->p[c->o++] = (unsigned char)(v >> (8 * i)); }
static void put_u64(Cursor *c, uint64_t v) { for (int i = 0; i < 8; i++) c->p[c->o++] = (unsigned char)(v >> (8 * i)); }
static void put_f64(Cursor *c, double x) { uint64_t v; memcpy(&v, &x, 8); put_u64(c, v); }
static void put_raw(Cursor *c, const void *s, size_t n) { memcpy(c->p + c->o, s, n); c->o += n; }
static uint32_t get_u32(Cursor *c) { uint32_t v = 0; for (int i = 0; i < 4; i++) v |= (uint32_t)c->p[c->o++] << (8 * i); return v; }
static uint64_t get_u64(Cursor *c) { uint64_t v = 0; for (int i = 0; i < 8; i++) v |= (uint64_t)c->p[c->o++] << (8 * i); return v; }
static double get_f64(Cursor *c) { uint64_t v = get_u64(c); double x; memcpy(&x, &v, 8); return x; }
static void get_raw(Cursor *c, void *d, size_t n) { memcpy(d, c->p + c->o, n); c->o += n; }

static void serialize(const Instance *inst, unsigned char *buf) {
    Cursor c = {buf, 0};
    char g[BLOB_GUID] = {0};
    const Simulator *s = &inst->sim;
    put_raw(&c, BLOB_MAGIC, 8);
    put_u32(&c, BLOB_VERSION);
    put_u32(&c, (uint32_t)BLOB_SIZE);
    snprintf(g, sizeof g, "%s", SHIP_GUID);
    put_raw(&c, g, BLOB_GUID);
    put_u32(&c, N_VARIABLES);
    for (int i = 0; i < N_VARIABLES; i++) put_f64(&c, inst->values[i]);
    put_f64(&c, inst->time);
    put_f64(&c, inst->stop_time);
    put_u32(&c, (uint32_t)inst->state);
    put_u32(&c, (uint32_t)inst->type);
    put_u32(&c, (uint32_t)inst->failed);
    put_raw(&c, inst->failed_msg, sizeof inst->failed_msg);
    for (int i = 0; i < N_STATES; i++) put_f64(&c, s->state[i]);
    put_f64(&c, s->rudder);
    put_f64(&c, s->rpm);
    put_f64(&c, s->GM);
    for (int i = 0; i < N_LOADS; i++) put_f64(&c, s->loads[i]);
    put_u32(&c, (uint32_t)s->warned);
    put_f64(&c, s->Fn_lin);
    for (int i = 0; i < 4; i++) put_f64(&c, s->env_inputs[i]);
    put_f64(&c, s->wave_factor);
    put_u64(&c, ship_fnv1a(buf, c.o));
}

/* Check a blob and decode it into `out` (values, time, failed, sim); the machine state into *mstate.
   Returns 0, or -1 with the reason logged. Nothing of `inst` changes. */
static int deserialize(Instance *inst, const char *fn, const unsigned char *buf, size_t size, Instance *out,
                       MachineState *mstate) {
    char why[MSG] = "", r[40];
    Cursor c = {(unsigned char *)buf, 0};
    if (buf == NULL) { ship_log(inst, fmi2Error, "%s: the FMU state is NULL", fn); return -1; }
    if (size < 16 || memcmp(buf, BLOB_MAGIC, 8) != 0) {
        ship_log(inst, fmi2Error, "%s: not an FMU state of %s (no %s header): refused, current state kept", fn,
              SHIP_MODEL_IDENTIFIER, BLOB_MAGIC);
        return -1;
    }
    c.o = 8;
    uint32_t version = get_u32(&c), total = get_u32(&c);
    if (version != BLOB_VERSION || total != (uint32_t)BLOB_SIZE || size != (size_t)BLOB_SIZE) {
        ship_log(inst, fmi2Error, "%s: FMU state layout version %u of %u bytes (%zu given); this FMU reads version %u of "
              "%d bytes: refused, current state kept", fn, version, total, size, BLOB_VERSION, (int)BLOB_SIZE);
        return -1;
    }
    if (ship_fnv1a(buf, BLOB_SIZE - 8) != (c.o = BLOB_SIZE - 8, get_u64(&c))) {
        ship_log(inst, fmi2Error, "%s: FMU state checksum mismatch (corrupted): refused, current state kept", fn);
        return -1;
    }
    c.o = 16;
    char g[BLOB_GUID + 1] = {0};
    get_raw(&c, g, BLOB_GUID);
    if (strcmp(g, SHIP_GUID) != 0) {
        ship_log(inst, fmi2Error, "%s: FMU state of another model (GUID %s, this is %s): refused, current state kept",
              fn, g, SHIP_GUID);
        return -1;
    }
    if (get_u32(&c) != N_VARIABLES) {
        ship_log(inst, fmi2Error, "%s: FMU state with another number of variables: refused", fn);
        return -1;
    }
    *out = *inst;
    for (int i = 0; i < N_VARIABLES; i++) out->values[i] = get_f64(&c);
    out->time = get_f64(&c);
    out->stop_time = get_f64(&c);
    *mstate = (MachineState)get_u32(&c);
    uint32_t taken_in = get_u32(&c);
    out->failed = (int)get_u32(&c);
    get_raw(&c, out->failed_msg, sizeof out->failed_msg);
    Simulator *s = &out->sim;
    for (int i = 0; i < N_STATES; i++) s->state[i] = get_f64(&c);
    s->rudder = get_f64(&c);
    s->rpm = get_f64(&c);
    s->GM = get_f64(&c);
    for (int i = 0; i < N_LOADS; i++) s->loads[i] = get_f64(&c);
    s->warned = (int)get_u32(&c);
    s->Fn_lin = get_f64(&c);
    double env_in[4];
    for (int i = 0; i < 4; i++) env_in[i] = get_f64(&c);
    double wave_factor = get_f64(&c);

    /* validated like any input: a crafted blob with a good checksum is still checked */
    for (int i = 0; i < N_VARIABLES; i++) {
        const VarInfo *vi = &VARIABLES[i];
        double v = out->values[i];
        if ((vi->type == VT_BOOLEAN && v != 0.0 && v != 1.0) ||
            ((vi->type == VT_INTEGER || vi->type == VT_ENUMERATION) && !(v == floor(v) && fabs(v) < 2147483648.0))) {
            char m[256];
            snprintf(m, sizeof m, "%s %s = %s", ship_type_name(vi->type), vi->name, ship_py_repr(v, r, sizeof r));
            ship_append(why, sizeof why, m);
        }
    }
    if (*mstate != S_INSTANTIATED && *mstate != S_INIT && !(*mstate & S_POST_INIT && (*mstate & (*mstate - 1)) == 0))
        ship_append(why, sizeof why, "unknown instance state");
    if (taken_in != (uint32_t)fmi2ModelExchange && taken_in != (uint32_t)fmi2CoSimulation)
        ship_append(why, sizeof why, "unknown interface");
    if (out->failed != 0 && out->failed != 1) ship_append(why, sizeof why, "bad failed flag");
    if (memchr(out->failed_msg, '\0', sizeof out->failed_msg) == NULL) ship_append(why, sizeof why, "unterminated message");
    else if (out->failed && !out->failed_msg[0]) ship_append(why, sizeof why, "failed without a reason");
    /* a clock beyond TIME_MAX would not advance by a step (1e300 + 0.1 == 1e300) */
    if (!(fabs(out->time) <= TIME_MAX) || !(out->stop_time >= out->time) ||
        !(out->stop_time <= TIME_MAX || out->stop_time == HUGE_VAL)) {
        char m[160], b[40];
        snprintf(m, sizeof m, "time = %s s, stop time = %s s (at most %g s)", ship_py_repr(out->time, r, sizeof r),
                 ship_py_repr(out->stop_time, b, sizeof b), TIME_MAX);
        ship_append(why, sizeof why, m);
    }
    if (!why[0] && !out->failed && (*mstate & S_POST_INIT)) ship_parameter_errors(out->values, why, sizeof why);
    int finite = isfinite(s->rudder) && isfinite(s->rpm) && isfinite(s->GM) && isfinite(s->Fn_lin);
    for (int i = 0; i < N_STATES; i++) finite = finite && isfinite(s->state[i]);
    for (int i = 0; i < N_LOADS; i++) finite = finite && isfinite(s->loads[i]);
    for (int i = 0; i < 4; i++) finite = finite && isfinite(env_in[i]);
    finite = finite && isfinite(wave_factor);
    if (!finite) ship_append(why, sizeof why, "non-finite simulator state");
    else {
        /* the inputs held over the last step (rudder, rpm, GM, loads, environment) must be ones the inputs may
           hold: the outputs are computed from them (a held GM of 1e308 gave K_wind = -inf) */
        double held[N_VARIABLES];
        char herr[MSG] = "";
        memcpy(held, out->values, sizeof held);
        held[VR_rudder] = s->rudder; held[VR_rpm] = s->rpm; held[VR_GM] = s->GM;
        held[VR_X_ext] = s->loads[0]; held[VR_Y_ext] = s->loads[1]; held[VR_K_ext] = s->loads[2];
        held[VR_N_ext] = s->loads[3];
        held[VR_current_speed] = env_in[0]; held[VR_current_direction] = env_in[1];
        held[VR_wind_speed] = env_in[2]; held[VR_wind_direction] = env_in[3];
        held[VR_wave_height_factor] = wave_factor;
        ship_input_errors(held, herr, sizeof herr);
        if (herr[0]) { /* "held inputs: " and the errors, no separator between (no second buffer on the stack) */
            ship_append(why, sizeof why, "held inputs: ");
            strncat(why, herr, sizeof why - strlen(why) - 1);
        }
    }
    /* A state taken in Model Exchange and restored in Model Exchange may hold what fmi2SetContinuousStates
       accepts (an integrator's trial point: the FMU returned it, so it restores it, FMI 2.0.4 2.1.8); any
       other (taken or restored in Co-Simulation) is held to what a doStep can end in. */
    int trial = taken_in == (uint32_t)fmi2ModelExchange && inst->type == fmi2ModelExchange;
    if (finite && (*mstate & S_POST_INIT)) {
        for (int i = 0; i < N_STATES; i++) {
            double bound = ship_state_bound(i, out->failed ? SHIP_PI / 2 : out->values[VR_rudder_max], trial);
            if (!(fabs(s->state[i]) <= bound)) {
                char m[128], b[40];
                snprintf(m, sizeof m, "state %d = %s beyond %s", i, ship_py_repr(s->state[i], r, sizeof r),
                         ship_py_repr(bound, b, sizeof b));
                ship_append(why, sizeof why, m);
                break;
            }
        }
        if (!(s->Fn_lin == -1.0 || (out->values[VR_free_surface] != 0.0 && s->Fn_lin >= 0.0 && s->Fn_lin <= 1.0)))
            ship_append(why, sizeof why, "free-surface Froude number out of range");
        /* a state no step could leave, also under a failed initialisation (its outputs are still read); not a
           trial point, which fmi2CompletedIntegratorStep ends as fmi2SetContinuousStates left it */
        char m[SIM_MSG];
        if (!why[0] && !trial && ship_simulator_state_error(s, s->state, m, sizeof m) != SIM_OK) ship_append(why, sizeof why, m);
    }
    if (s->warned & ~(WARN_U_MIN | WARN_PHI | WARN_REVERSE | WARN_RPM_MAX)) ship_append(why, sizeof why, "bad warning flags");
    if (why[0]) {
        ship_log(inst, fmi2Error, "%s: FMU state refused, current state kept: %s", fn, why);
        return -1;
    }
    /* the model (coefficients, limits, mass matrix, free-surface reference) from the restored values */
    if (!out->failed && (*mstate & S_POST_INIT)) {
        Setup st = ship_setup_of(out->values);
        Simulator fresh;
        double keep[N_STATES + 3 + N_LOADS + 1];
        int warned = s->warned;
        memcpy(keep, s->state, sizeof(double) * N_STATES);
        keep[N_STATES] = s->rudder; keep[N_STATES + 1] = s->rpm; keep[N_STATES + 2] = s->GM;
        memcpy(keep + N_STATES + 3, s->loads, sizeof(double) * N_LOADS);
        keep[N_STATES + 3 + N_LOADS] = s->Fn_lin;
        st.start_steady = 0; /* the state is restored: no steady-speed search */
        /* the sea (if any) in the scratch storage: restore() makes it the instance's, a refusal leaves it */
        Waves *store = st.wave_Hs != 0.0 ? ship_waves(inst, 1) : NULL;
        if ((st.wave_Hs != 0.0 && !store) ||
            ship_simulator_init(&fresh, &st, keep[N_STATES + 1], keep[N_STATES], keep[N_STATES + 2], store) != 0) {
            ship_log(inst, fmi2Error, "%s: FMU state refused, current state kept: no memory for its sea", fn);
            return -1;
        }
        memcpy(fresh.state, keep, sizeof(double) * N_STATES);
        memcpy(fresh.loads, keep + N_STATES + 3, sizeof(double) * N_LOADS);
        fresh.Fn_lin = keep[N_STATES + 3 + N_LOADS];
        /* the factors are a function of the Froude number they were taken at: recompute, bit for bit */
        if (fresh.Fn_lin == -1.0) memcpy(fresh.lin, fresh.model.base_linear, sizeof fresh.lin);
        else ship_model_linear(&fresh.model, fresh.Fn_lin, fresh.lin);
        fresh.warned = warned;
        fresh.setup = ship_setup_of(out->values);
        ship_simulator_set_environment(&fresh, env_in[0], env_in[1], env_in[2], env_in[3]);
        fresh.wave_factor = wave_factor;
        *s = fresh;
    }
    return 0;
}

static fmi2Status restore(Instance *inst, const char *fn, const unsigned char *buf, size_t size) {
    Instance tmp;
    MachineState ms;
    if (deserialize(inst, fn, buf, size, &tmp, &ms) != 0) return fmi2Error;
    /* The machine state is part of the FMU state (FMI 2.0 2.1.8; the Reference-FMUs restore it too):
       - a state taken before the end of initialisation (instantiated or initialization mode: the values and the
         experiment; the simulator is made from them by fmi2ExitInitializationMode, as in a plain run) is
         restored with its mode before the end of initialisation;
       - a state taken after initialisation is restored after it, keeping the instance's mode (terminated goes
         back to step complete / event mode), or in the instantiated state of a fresh instance: the instance
         then continues from it without initialisation (fmusim --initial-fmu-state-file: instantiate, restore,
         fmi2DoStep / the integrator), in step complete (CS) or in the blob's event or continuous-time mode (ME).
       Other mixes (a running instance back to before initialisation; a running state into initialization
       mode) are refused. */
    int pre_blob = (ms & (S_INSTANTIATED | S_INIT)) != 0, pre_now = (inst->state & (S_INSTANTIATED | S_INIT)) != 0;
    int into_fresh = inst->state == S_INSTANTIATED && !pre_blob;
    if (pre_blob != pre_now && !into_fresh) {
        ship_log(inst, fmi2Error, "%s: an FMU state taken %s initialisation cannot be restored %s it%s: refused, "
                 "current state kept", fn, pre_blob ? "during" : "after",
                 pre_now ? "before the end of" : "after",
                 pre_now ? " (only in the instantiated state, before fmi2EnterInitializationMode)" : "");
        return fmi2Error;
    }
    if (!pre_blob) {
        inst->sim = tmp.sim;
        if (inst->sim.w && inst->sim.w == inst->waves[1]) { /* its sea was built in the scratch storage */
            inst->waves[1] = inst->waves[0];
            inst->waves[0] = inst->sim.w;
        }
    }
    memcpy(inst->values, tmp.values, sizeof inst->values);
    ship_values_written(inst);
    inst->time = tmp.time;
    inst->stop_time = tmp.stop_time;
    inst->failed = tmp.failed;
    memcpy(inst->failed_msg, tmp.failed_msg, sizeof inst->failed_msg);
    if (pre_blob) inst->state = ms;
    else if (into_fresh)
        inst->state = inst->type == fmi2CoSimulation ? S_STEP_COMPLETE : ms == S_CONTINUOUS ? S_CONTINUOUS : S_EVENT;
    else if (inst->state == S_TERMINATED)
        inst->state = inst->type == fmi2CoSimulation ? S_STEP_COMPLETE : S_EVENT;
    inst->terminated = 0; /* another state: a step from it may go on */
    inst->repeats = 0;
    return fmi2OK;
}

/* FMI 2.0.4 table 2.1 (and 3.2.3, 4.2.4): the FMU state functions in every state of a live instance */
#define S_STATE S_ANY

/* The FMU states this instance made and has not freed: a handle is looked up by its address, so a NULL,
   freed, uninitialised or foreign handle is refused without reading the memory it points to. A state moves
   to another instance by fmi2SerializeFMUstate / fmi2DeSerializeFMUstate. */
static StateBox *own_state(const Instance *inst, fmi2FMUstate s) {
    for (StateBox *b = inst->states; b; b = b->next)
        if ((void *)b == s) return b;
    return NULL;
}

/* whether p is the address of a state this instance freed lately (the last FREED_RING): compared only */
static int freed_state(const Instance *inst, const void *p) {
    for (int i = 0; i < FREED_RING; i++)
        if (p != NULL && inst->freed[i] == p) return 1;
    return 0;
}

static void forget_freed(Instance *inst, const void *p) { /* the allocator gave the address back: live again */
    for (int i = 0; i < FREED_RING; i++)
        if (inst->freed[i] == p) inst->freed[i] = NULL;
}

static StateBox *new_state(Instance *inst, const char *fn) {
    StateBox *b = (StateBox *)ship_alloc(inst, sizeof(StateBox) + BLOB_SIZE);
    if (!b) { ship_log(inst, fmi2Error, "%s: out of memory", fn); return NULL; }
    forget_freed(inst, b);
    b->tag = TAG_STATE;
    b->next = inst->states;
    inst->states = b;
    return b;
}

static StateBox *state_of(Instance *inst, const char *fn, fmi2FMUstate s) {
    StateBox *b = own_state(inst, s);
    if (!b) ship_log(inst, fmi2Error, "%s: %s is not an FMU state of this instance (%s): refused, nothing changed", fn,
                  s ? "the handle" : "NULL", s ? "freed, never returned by fmi2GetFMUstate or "
                  "fmi2DeSerializeFMUstate here, or another instance's: move states with fmi2SerializeFMUstate" : "no state");
    return b;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    BEGIN("fmi2GetFMUstate", S_STATE);
    NEED(FMUstate != NULL, "fmi2GetFMUstate", "FMUstate is NULL");
    /* *FMUstate != NULL: a state returned before, to be reused (FMI 2.0 2.1.8); anything else gets a new one */
    StateBox *box = *FMUstate ? own_state(inst, *FMUstate) : NULL;
    if (!box && !(box = new_state(inst, "fmi2GetFMUstate"))) return fmi2Error;
    serialize(inst, box->blob);
    *FMUstate = box;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    BEGIN("fmi2SetFMUstate", S_STATE);
    StateBox *box = state_of(inst, "fmi2SetFMUstate", FMUstate);
    if (!box) return fmi2Error;
    return restore(inst, "fmi2SetFMUstate", box->blob, BLOB_SIZE);
}

/* FMUstate should be the address of the host's handle. Before it is read, the pointer itself is compared
   with this instance's live states (fmusim passes the handle itself: that state is freed) and with the
   addresses of the states it freed lately (that handle again: refused without reading freed memory). Any
   other pointer is dereferenced: a wild one (neither a live handle's address nor a state of this FMU) is
   the host's undefined behaviour, as FMI 2.0 has it. */
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    BEGIN("fmi2FreeFMUstate", S_ANY);
    NEED(FMUstate != NULL, "fmi2FreeFMUstate", "FMUstate is NULL");
    StateBox *box = own_state(inst, (fmi2FMUstate)FMUstate);
    int handle_given = box != NULL;
    if (handle_given) {
        /* the handle itself where its address belongs (fmusim's FMIRestoreFMUStateFromFile and
           FMISaveFMUStateToFile do this): a live state of this instance, found by address, so it is freed;
           *FMUstate is the state's own memory, not the host's variable, and is not written */
        ship_log(inst, fmi2Warning, "fmi2FreeFMUstate: given an FMU state where the address of one belongs "
                 "(fmi2FMUstate *): the state is freed, the host's variable is not set to NULL");
    } else if (freed_state(inst, (const void *)FMUstate)) {
        ship_log(inst, fmi2Error, "fmi2FreeFMUstate: given an FMU state this instance has freed already, where "
                 "the address of a handle belongs (fmi2FMUstate *): refused, nothing read or freed");
        return fmi2Error;
    } else {
        if (*FMUstate == NULL) return fmi2OK; /* nothing to free, as free(NULL) */
        box = state_of(inst, "fmi2FreeFMUstate", *FMUstate);
        if (!box) return fmi2Error;
    }
    for (StateBox **p = &inst->states; *p; p = &(*p)->next) {
        if (*p == box) { *p = box->next; break; }
    }
    inst->freed[inst->freed_next] = box;
    inst->freed_next = (inst->freed_next + 1) % FREED_RING;
    ship_free_state(inst, box);
    if (!handle_given) *FMUstate = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    BEGIN("fmi2SerializedFMUstateSize", S_ANY);
    NEED(size != NULL, "fmi2SerializedFMUstateSize", "size is NULL");
    if (!state_of(inst, "fmi2SerializedFMUstateSize", FMUstate)) return fmi2Error;
    *size = BLOB_SIZE;
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
    BEGIN("fmi2SerializeFMUstate", S_ANY);
    NEED(serializedState != NULL, "fmi2SerializeFMUstate", "the buffer is NULL");
    StateBox *box = state_of(inst, "fmi2SerializeFMUstate", FMUstate);
    if (!box) return fmi2Error;
    if (size < (size_t)BLOB_SIZE) {
        ship_log(inst, fmi2Error, "fmi2SerializeFMUstate: buffer of %zu bytes, %d needed", size, (int)BLOB_SIZE);
        return fmi2Error;
    }
    memcpy(serializedState, box->blob, BLOB_SIZE);
    return fmi2OK;
}

/* *FMUstate is an output (FMI 2.0 2.1.8): it is written, never read; a new state every time */
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate) {
    BEGIN("fmi2DeSerializeFMUstate", S_ANY);
    NEED(FMUstate != NULL, "fmi2DeSerializeFMUstate", "FMUstate is NULL");
    Instance tmp;
    MachineState ms;
    if (deserialize(inst, "fmi2DeSerializeFMUstate", (const unsigned char *)serializedState, size, &tmp, &ms) != 0)
        return fmi2Error;
    StateBox *box = new_state(inst, "fmi2DeSerializeFMUstate");
    if (!box) return fmi2Error;
    memcpy(box->blob, serializedState, BLOB_SIZE);
    *FMUstate = box;
    return fmi2OK;
}
