/* The FMI 3.0 layer over the instance layer of fmi2/ (the split of the Modelica Reference-FMUs: one instance layer,
 * an API layer per FMI version; docs/FMI3.md).
 *
 * fmi2/*.c is compiled into this binary with FMI2_FUNCTION_PREFIX=ship2_ (fmi2Functions.h then names every function
 * ship2_fmi2... and exports none): the instance, its value checks, the simulator, the FMU-state blobs, the refusals
 * and their log lines are those of the FMI 2 FMU, the same code. This file adds what FMI 3.0 has and FMI 2.0 has
 * not: its function signatures and types (Float64, Int32, Boolean; nValues), its state machine's names, the
 * independent variable `time`, Co-Simulation early return, the Model Exchange event functions' FMI 3 form.
 * Messages of the instance layer name fmi2 functions; relay() rewrites each such name to its FMI 3.0 counterpart
 * before the host's logMessage sees it. */
#include <ctype.h>
#include <stdbool.h>

#include "fmi3Functions.h"
#include "../fmi2/fmi2.h"

#define TAG_FMI3 0x5348495046334d49ULL /* "SHIPF3MI" */
#define VR_TIME (VR_DER0 + N_STATES)    /* the independent variable (FMI 3.0 2.4.7.4: exactly one) */

typedef struct {
    uint64_t tag;
    Instance *in;                    /* the instance layer (fmi2/) */
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
    int early_allowed;               /* fmi3InstantiateCoSimulation's earlyReturnAllowed */
    double ended;                    /* the time of an early return with terminateSimulation, else NaN */
    int holding;                     /* relay() keeps the messages (a whole step tried before an early return) */
    int n_held;
    const char *answering;           /* the FMI 3 function being answered (BEGIN3): relay() names it */
    struct { fmi3Status status; const char *category; char text[1024]; } held[8];
} Fmu3;

/* ------------------------------------------------------------------------------------------ logging */

/* the FMI 3.0 name of an FMI 2.0 name in the instance layer's messages (NULL: the same name with fmi3) */
static const char *fmi3_name(const char *tok, size_t n) {
    static const char *const map[][2] = {
        {"fmi2SetupExperiment", "fmi3EnterInitializationMode"}, {"fmi2GetReal", "fmi3GetFloat64"},
        {"fmi2SetReal", "fmi3SetFloat64"}, {"fmi2GetInteger", "fmi3GetInt32"}, {"fmi2SetInteger", "fmi3SetInt32"},
        {"fmi2NewDiscreteStates", "fmi3UpdateDiscreteStates"}, {"fmi2GetDerivatives", "fmi3GetContinuousStateDerivatives"},
        {"fmi2GetFMUstate", "fmi3GetFMUState"}, {"fmi2SetFMUstate", "fmi3SetFMUState"},
        {"fmi2FreeFMUstate", "fmi3FreeFMUState"}, {"fmi2SerializedFMUstateSize", "fmi3SerializedFMUStateSize"},
        {"fmi2SerializeFMUstate", "fmi3SerializeFMUState"}, {"fmi2DeSerializeFMUstate", "fmi3DeserializeFMUState"},
        {"fmi2FMUstate", "fmi3FMUState"}, {"fmi2Terminated", "terminateSimulation"},
        {"fmi2GetRealOutputDerivatives", "fmi3GetOutputDerivatives"},
        {"fmi2ModelExchange", "Model Exchange"}, {"fmi2CoSimulation", "Co-Simulation"},
    };
    for (size_t k = 0; k < sizeof map / sizeof map[0]; k++)
        if (strlen(map[k][0]) == n && strncmp(tok, map[k][0], n) == 0) return map[k][1];
    return NULL;
}

/* the instance layer's logger (printf-like: its text comes with '%' doubled): every fmi2 name rewritten, "FMI 2.0"
   as "FMI 3.0" where it names the state machine, then the host's logMessage */
static void relay(fmi2ComponentEnvironment envp, fmi2String name, fmi2Status status, fmi2String category,
                  fmi2String message, ...) {
    (void)name;
    const Fmu3 *f = (const Fmu3 *)envp;
    if (!f || !f->log) return;
    char raw[2 * MSG], out[2 * MSG + 256];
    va_list ap;
    va_start(ap, message);
    vsnprintf(raw, sizeof raw, message ? message : "", ap);
    va_end(ap);
    size_t o = 0;
    for (const char *p = raw; *p && o + 1 < sizeof out;) {
        if (strncmp(p, "fmi2", 4) == 0 && (p == raw || !(isalnum((unsigned char)p[-1]) || p[-1] == '_'))) {
            size_t n = 4;
            while (isalnum((unsigned char)p[n]) || p[n] == '_') n++;
            const char *rep = fmi3_name(p, n);
            char buf[96];
            if (!rep) { /* fmi2Xyz -> fmi3Xyz */
                snprintf(buf, sizeof buf, "fmi3%.*s", (int)(n - 4 < 80 ? n - 4 : 80), p + 4);
                rep = buf;
            }
            int w = snprintf(out + o, sizeof out - o, "%s", rep);
            o += w > 0 ? (size_t)w : 0;
            if (o >= sizeof out) o = sizeof out - 1;
            p += n;
        } else if (strncmp(p, "(FMI 2.0 state machine)", 23) == 0 || strncmp(p, "state step complete", 19) == 0) {
            int two = p[1] == 'F';
            int w = snprintf(out + o, sizeof out - o, two ? "(FMI 3.0 state machine)" : "state step mode");
            o += w > 0 ? (size_t)w : 0;
            if (o >= sizeof out) o = sizeof out - 1;
            p += two ? 23 : 19;
        } else {
            out[o++] = *p++;
        }
    }
    out[o] = '\0';
    if (f->answering && strncmp(out, "fmi3", 4) != 0) { /* a line of the instance layer's that names no function */
        char named[sizeof out];
        snprintf(named, sizeof named, "%s: %s", f->answering, out);
        memcpy(out, named, sizeof out);
    }
    if (f->holding) { /* kept until the step is known to be complete (then sent) or not (then dropped) */
        Fmu3 *g = (Fmu3 *)envp;
        if (g->n_held < (int)(sizeof g->held / sizeof g->held[0])) {
            g->held[g->n_held].status = (fmi3Status)status;
            g->held[g->n_held].category = category; /* the instance layer's static names */
            snprintf(g->held[g->n_held].text, sizeof g->held[0].text, "%s", out);
            g->n_held++;
        }
        return;
    }
    f->log(f->env, (fmi3Status)status, category, out);
}

static void release_held(Fmu3 *f, int send) {
    for (int k = 0; send && f->log && k < f->n_held; k++) f->log(f->env, f->held[k].status, f->held[k].category,
                                                                   f->held[k].text);
    f->n_held = 0;
    f->holding = 0;
}

/* a message of this layer, through the instance layer's filter (logging on, categories) */
#define LOG3(f, status, ...) ship_log((f)->in, (fmi2Status)(status), __VA_ARGS__)

#define BEGIN3(fn, mask)                                                          \
    Fmu3 *f = (Fmu3 *)instance;                                                   \
    if (f == NULL || f->tag != TAG_FMI3) return fmi3Error;                        \
    Instance *inst = f->in;                                                       \
    f->answering = (fn);                                                          \
    if (!(inst->state & (mask))) return (fmi3Status)ship_bad_state(inst, fn)

#define NEED3(cond, fn, what)                                                    \
    do {                                                                         \
        if (!(cond)) {                                                           \
            LOG3(f, fmi3Error, "%s: %s", fn, what);                              \
            return fmi3Error;                                                    \
        }                                                                        \
    } while (0)

#define ONLY_ME(fn)                                                                                         \
    if (inst->type != fmi2ModelExchange) {                                                                  \
        LOG3(f, fmi3Error, "%s is a Model Exchange function; this instance is Co-Simulation", fn);          \
        return fmi3Error;                                                                                    \
    }

/* ------------------------------------------------------------------------------------------ basics */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    BEGIN3("fmi3SetDebugLogging", S_ANY);
    return (fmi3Status)fmi2SetDebugLogging(inst, loggingOn ? fmi2True : fmi2False, nCategories, categories);
}

static fmi3Instance instantiate(const char *fn, fmi3String name, fmi3String token, fmi3Boolean loggingOn,
                                fmi2Type type, fmi3InstanceEnvironment env, fmi3LogMessageCallback log, int early) {
    if (token == NULL || strcmp(token, SHIP_GUID) != 0) {
        if (log) {
            char m[512];
            snprintf(m, sizeof m, "%s: instantiationToken %s does not match this FMU's %s (modelDescription.xml and "
                     "binary from different builds?)", fn, token ? token : "NULL", SHIP_GUID);
            log(env, fmi3Error, "logStatusError", m);
        }
        return NULL;
    }
    Fmu3 *f = (Fmu3 *)calloc(1, sizeof(Fmu3));
    if (!f) return NULL;
    f->env = env;
    f->log = log;
    f->early_allowed = early;
    f->ended = NAN;
    fmi2CallbackFunctions cb;
    memset(&cb, 0, sizeof cb); /* no allocator: the C library's (FMI 3.0 has none) */
    cb.logger = relay;
    cb.componentEnvironment = f;
    f->in = (Instance *)fmi2Instantiate(name, type, token, NULL, &cb, fmi2False, loggingOn ? fmi2True : fmi2False);
    if (!f->in) { free(f); return NULL; }
    f->tag = TAG_FMI3;
    return f;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment, fmi3LogMessageCallback logMessage) {
    (void)resourcePath; (void)visible; /* nothing to load: the tables are compiled in */
    return instantiate("fmi3InstantiateModelExchange", instanceName, instantiationToken, loggingOn, fmi2ModelExchange,
                       instanceEnvironment, logMessage, 0);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment, fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    (void)resourcePath; (void)visible; (void)requiredIntermediateVariables; (void)intermediateUpdate;
    /* hasEventMode = false (no clocks, no events in a step) and providesIntermediateUpdate = false */
    if (eventModeUsed || nRequiredIntermediateVariables > 0) {
        if (logMessage)
            logMessage(instanceEnvironment, fmi3Error, "logStatusError", eventModeUsed ?
                       "fmi3InstantiateCoSimulation: eventModeUsed = true, but this FMU has no event mode in "
                       "Co-Simulation (hasEventMode = false): instantiate with eventModeUsed = false" :
                       "fmi3InstantiateCoSimulation: requiredIntermediateVariables given, but this FMU provides no "
                       "intermediate update (providesIntermediateUpdate = false)");
        return NULL;
    }
    return instantiate("fmi3InstantiateCoSimulation", instanceName, instantiationToken, loggingOn, fmi2CoSimulation,
                       instanceEnvironment, logMessage, earlyReturnAllowed != 0);
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption) {
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    if (logMessage)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError", "fmi3InstantiateScheduledExecution: this FMU "
                   "has no Scheduled Execution interface (Co-Simulation and Model Exchange only)");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance) {
    Fmu3 *f = (Fmu3 *)instance;
    if (!f || f->tag != TAG_FMI3) return; /* NULL, or freed already */
    f->tag = TAG_FREED;
    fmi2FreeInstance(f->in);
    free(f);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    BEGIN3("fmi3EnterInitializationMode", S_INSTANTIATED);
    /* a bad time is kept as the reason to refuse fmi3ExitInitializationMode (as fmi2SetupExperiment does) */
    fmi2Status s = fmi2SetupExperiment(inst, toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime);
    fmi2Status e = fmi2EnterInitializationMode(inst);
    return (fmi3Status)(s > e ? s : e);
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    BEGIN3("fmi3ExitInitializationMode", S_INIT);
    return (fmi3Status)fmi2ExitInitializationMode(inst);
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    BEGIN3("fmi3EnterEventMode", S_ANY);
    if (inst->type != fmi2ModelExchange) {
        LOG3(f, fmi3Error, "fmi3EnterEventMode: this Co-Simulation FMU has no event mode (hasEventMode = false)");
        return fmi3Error;
    }
    return (fmi3Status)fmi2EnterEventMode(inst);
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
    BEGIN3("fmi3Terminate", S_STEP_COMPLETE | S_EVENT | S_CONTINUOUS);
    return (fmi3Status)fmi2Terminate(inst);
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    BEGIN3("fmi3Reset", S_ANY);
    f->ended = NAN;
    return (fmi3Status)fmi2Reset(inst);
}

/* ------------------------------------------------------------------------------------------ get and set */

#define S_GET3 (S_INIT | S_POST_INIT)
#define S_SET3 (S_INSTANTIATED | S_INIT | S_STEP_COMPLETE | S_EVENT | S_CONTINUOUS)

/* FMI 3.0 types of the table's: Real -> Float64, Integer -> Int32, Boolean, Enumeration -> Int64 */
static const char *type3(int vt) {
    static const char *const names[] = {"Float64", "Int32", "Boolean", "Enumeration (Int64)"};
    return names[vt];
}

/* vr[] all scalars of table type vt (Float64 also the derivatives and time when get), nValues = nvr; else logged */
static int check3(Fmu3 *f, const char *fn, const fmi3ValueReference vr[], size_t nvr, size_t nValues, int vt, int set) {
    if (nvr > 0 && vr == NULL) { LOG3(f, fmi3Error, "%s: valueReferences is NULL", fn); return -1; }
    if (nValues != nvr) {
        LOG3(f, fmi3Error, "%s: nValues = %zu for %zu value references: every variable of this FMU is a scalar", fn,
             nValues, nvr);
        return -1;
    }
    for (size_t i = 0; i < nvr; i++) {
        if (vt == VT_REAL && vr[i] == VR_TIME) {
            if (set) {
                LOG3(f, fmi3Error, "%s: time (value reference %u) is the independent variable: it cannot be set "
                     "(fmi3EnterInitializationMode's startTime, fmi3SetTime, fmi3DoStep move it)", fn, vr[i]);
                return -1;
            }
            continue;
        }
        if (vr[i] >= (fmi3ValueReference)N_VARIABLES) {
            if (vt == VT_REAL && !set && vr[i] < (fmi3ValueReference)(VR_DER0 + N_STATES)) continue;
            LOG3(f, fmi3Error, "%s: value reference %u is not a %s variable of this FMU (0..%d)", fn, vr[i], type3(vt),
                 VR_TIME);
            return -1;
        }
        const VarInfo *vi = &VARIABLES[vr[i]];
        if (vi->type != vt) {
            LOG3(f, fmi3Error, "%s: variable %s (value reference %u) is of type %s, not %s", fn, vi->name, vr[i],
                 type3(vi->type), type3(vt));
            return -1;
        }
    }
    return 0;
}

static int has_time(const fmi3ValueReference vr[], size_t nvr) {
    for (size_t i = 0; i < nvr; i++)
        if (vr[i] == VR_TIME) return 1;
    return 0;
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[],
                          size_t nValues) {
    BEGIN3("fmi3GetFloat64", S_GET3);
    if (check3(f, "fmi3GetFloat64", vr, nvr, nValues, VT_REAL, 0)) return fmi3Error;
    NEED3(nvr == 0 || values, "fmi3GetFloat64", "values is NULL");
    if (!has_time(vr, nvr)) return (fmi3Status)fmi2GetReal(inst, vr, nvr, values);
    for (size_t i = 0; i < nvr; i++) { /* time among them: one at a time (rare) */
        if (vr[i] == VR_TIME) values[i] = inst->time;
        else if (fmi2GetReal(inst, vr + i, 1, values + i) != fmi2OK) return fmi3Error;
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 values[],
                          size_t nValues) {
    BEGIN3("fmi3SetFloat64", S_SET3);
    if (check3(f, "fmi3SetFloat64", vr, nvr, nValues, VT_REAL, 1)) return fmi3Error;
    return (fmi3Status)fmi2SetReal(inst, vr, nvr, values);
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Int32 values[],
                        size_t nValues) {
    BEGIN3("fmi3GetInt32", S_GET3);
    if (check3(f, "fmi3GetInt32", vr, nvr, nValues, VT_INTEGER, 0)) return fmi3Error;
    return (fmi3Status)fmi2GetInteger(inst, vr, nvr, (fmi2Integer *)values); /* fmi2Integer is int, fmi3Int32 int32_t */
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Int32 values[],
                        size_t nValues) {
    BEGIN3("fmi3SetInt32", S_SET3);
    if (check3(f, "fmi3SetInt32", vr, nvr, nValues, VT_INTEGER, 1)) return fmi3Error;
    return (fmi3Status)fmi2SetInteger(inst, vr, nvr, (const fmi2Integer *)values);
}

/* Booleans go one by one: fmi3Boolean is a bool, fmi2Boolean an int */
fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Boolean values[],
                          size_t nValues) {
    BEGIN3("fmi3GetBoolean", S_GET3);
    if (check3(f, "fmi3GetBoolean", vr, nvr, nValues, VT_BOOLEAN, 0)) return fmi3Error;
    NEED3(nvr == 0 || values, "fmi3GetBoolean", "values is NULL");
    for (size_t i = 0; i < nvr; i++) {
        fmi2Boolean b;
        if (fmi2GetBoolean(inst, vr + i, 1, &b) != fmi2OK) return fmi3Error;
        values[i] = b != fmi2False;
    }
    return fmi3OK;
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Boolean values[],
                          size_t nValues) {
    BEGIN3("fmi3SetBoolean", S_SET3);
    if (check3(f, "fmi3SetBoolean", vr, nvr, nValues, VT_BOOLEAN, 1)) return fmi3Error;
    NEED3(nvr == 0 || values, "fmi3SetBoolean", "values is NULL");
    /* any nonzero byte is true: read as bytes, a host's 2 (through ctypes, say) is no invalid bool load */
    const unsigned char *bytes = (const unsigned char *)values;
    for (size_t i = 0; i < nvr; i++) { /* checked whole first, as fmi2SetBoolean does */
        fmi2Boolean b = bytes[i * sizeof(fmi3Boolean)] ? fmi2True : fmi2False;
        if (fmi2SetBoolean(inst, vr + i, 0, &b) != fmi2OK) return fmi3Error;
    }
    for (size_t i = 0; i < nvr; i++) {
        fmi2Boolean b = bytes[i * sizeof(fmi3Boolean)] ? fmi2True : fmi2False;
        if (fmi2SetBoolean(inst, vr + i, 1, &b) != fmi2OK) return fmi3Error;
    }
    return fmi3OK;
}

/* the types this FMU has no variable of: any value reference is refused (an empty call is fine) */
static fmi3Status none_of(fmi3Instance instance, const char *fn, const char *type, const fmi3ValueReference vr[],
                          size_t nvr, int set) {
    BEGIN3(fn, set ? S_SET3 : S_GET3);
    if (nvr == 0) return fmi3OK;
    LOG3(f, fmi3Error, "%s: this FMU has no %s variables (value reference %u)", fn, type, vr ? vr[0] : 0u);
    return fmi3Error;
}

#define NONE_GET(T, CT)                                                                                         \
    fmi3Status fmi3Get##T(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, CT values[],       \
                          size_t nValues) {                                                                     \
        (void)values; (void)nValues;                                                                            \
        return none_of(instance, "fmi3Get" #T, #T, vr, nvr, 0);                                                 \
    }                                                                                                           \
    fmi3Status fmi3Set##T(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const CT values[], \
                          size_t nValues) {                                                                     \
        (void)values; (void)nValues;                                                                            \
        return none_of(instance, "fmi3Set" #T, #T, vr, nvr, 1);                                                 \
    }
NONE_GET(Float32, fmi3Float32)
NONE_GET(Int8, fmi3Int8)
NONE_GET(UInt8, fmi3UInt8)
NONE_GET(Int16, fmi3Int16)
NONE_GET(UInt16, fmi3UInt16)
NONE_GET(UInt32, fmi3UInt32)
NONE_GET(UInt64, fmi3UInt64)
NONE_GET(String, fmi3String)

/* Int64 is the type of FMI 3.0 enumerations: this table has none (roll_model, restoring ... are Int32) */
fmi3Status fmi3GetInt64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Int64 values[],
                        size_t nValues) {
    (void)values; (void)nValues;
    return none_of(instance, "fmi3GetInt64", "Int64 or Enumeration", vr, nvr, 0);
}
fmi3Status fmi3SetInt64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Int64 values[],
                        size_t nValues) {
    (void)values; (void)nValues;
    return none_of(instance, "fmi3SetInt64", "Int64 or Enumeration", vr, nvr, 1);
}

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, size_t valueSizes[],
                         fmi3Binary values[], size_t nValues) {
    (void)valueSizes; (void)values; (void)nValues;
    return none_of(instance, "fmi3GetBinary", "Binary", vr, nvr, 0);
}
fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues) {
    (void)valueSizes; (void)values; (void)nValues;
    return none_of(instance, "fmi3SetBinary", "Binary", vr, nvr, 1);
}
fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Clock values[]) {
    (void)values;
    return none_of(instance, "fmi3GetClock", "Clock", vr, nvr, 0);
}
fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Clock values[]) {
    (void)values;
    return none_of(instance, "fmi3SetClock", "Clock", vr, nvr, 1);
}

/* ------------------------------------------------------------------------------------------ dependencies */

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference valueReference,
                                               size_t *nDependencies) {
    (void)nDependencies;
    BEGIN3("fmi3GetNumberOfVariableDependencies", S_ANY);
    LOG3(f, fmi3Error, "fmi3GetNumberOfVariableDependencies (value reference %u): not provided "
         "(providesPerElementDependencies = false: every variable is a scalar, its dependencies are those of "
         "modelDescription.xml's ModelStructure)", valueReference);
    return fmi3Error;
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[], fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies) {
    (void)elementIndicesOfDependent; (void)independents; (void)elementIndicesOfIndependents; (void)dependencyKinds;
    (void)nDependencies;
    BEGIN3("fmi3GetVariableDependencies", S_ANY);
    LOG3(f, fmi3Error, "fmi3GetVariableDependencies (value reference %u): not provided "
         "(providesPerElementDependencies = false: every variable is a scalar, its dependencies are those of "
         "modelDescription.xml's ModelStructure)", dependent);
    return fmi3Error;
}

/* ------------------------------------------------------------------------------------------ FMU states */
/* the instance layer's: versioned, checksummed blobs, validated on restore (fmi2/states.c) */

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    BEGIN3("fmi3GetFMUState", S_ANY);
    return (fmi3Status)fmi2GetFMUstate(inst, (fmi2FMUstate *)FMUState);
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    BEGIN3("fmi3SetFMUState", S_ANY);
    fmi2Status s = fmi2SetFMUstate(inst, (fmi2FMUstate)FMUState);
    if (s == fmi2OK) f->ended = NAN; /* another state: a step from it may go on */
    return (fmi3Status)s;
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    BEGIN3("fmi3FreeFMUState", S_ANY);
    return (fmi3Status)fmi2FreeFMUstate(inst, (fmi2FMUstate *)FMUState);
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size) {
    BEGIN3("fmi3SerializedFMUStateSize", S_ANY);
    return (fmi3Status)fmi2SerializedFMUstateSize(inst, (fmi2FMUstate)FMUState, size);
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[], size_t size) {
    BEGIN3("fmi3SerializeFMUState", S_ANY);
    return (fmi3Status)fmi2SerializeFMUstate(inst, (fmi2FMUstate)FMUState, (fmi2Byte *)serializedState, size);
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState) {
    BEGIN3("fmi3DeserializeFMUState", S_ANY);
    return (fmi3Status)fmi2DeSerializeFMUstate(inst, (const fmi2Byte *)serializedState, size, (fmi2FMUstate *)FMUState);
}

/* ------------------------------------------------------------------------------------------ derivatives */

/* The exact partial derivatives (FMI 3.0 §3.2.11): the instance layer's ship_directional (J·seed) and ship_adjoint
   (seedᵀ·J), as fmi2GetDirectionalDerivative has them (docs/NATIVE.md "Directional derivatives"); FMI 3 adds the
   lengths of the seed and the sensitivity, checked against the lists they run over. */
static fmi3Status partials(Fmu3 *f, const char *fn, int adjoint, const fmi3ValueReference unknowns[], size_t nUnknowns,
                           const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                           fmi3Float64 sensitivity[], size_t nSensitivity) {
    size_t want_seed = adjoint ? nUnknowns : nKnowns, want_sens = adjoint ? nKnowns : nUnknowns;
    if (nSeed != want_seed || nSensitivity != want_sens) {
        LOG3(f, fmi3Error, "%s: nSeed = %zu and nSensitivity = %zu, but the seed runs over the %s (%zu) and the "
             "sensitivity over the %s (%zu)", fn, nSeed, nSensitivity, adjoint ? "unknowns" : "knowns", want_seed,
             adjoint ? "knowns" : "unknowns", want_sens);
        return fmi3Error;
    }
    int rc = adjoint ? ship_adjoint(f->in, fn, unknowns, nUnknowns, knowns, nKnowns, seed, sensitivity)
                     : ship_directional(f->in, fn, unknowns, nUnknowns, knowns, nKnowns, seed, sensitivity);
    return rc ? fmi3Error : fmi3OK;
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                        size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    BEGIN3("fmi3GetDirectionalDerivative", S_ANY);
    (void)inst;
    return partials(f, "fmi3GetDirectionalDerivative", 0, unknowns, nUnknowns, knowns, nKnowns, seed, nSeed,
                    sensitivity, nSensitivity);
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    BEGIN3("fmi3GetAdjointDerivative", S_ANY);
    (void)inst;
    return partials(f, "fmi3GetAdjointDerivative", 1, unknowns, nUnknowns, knowns, nKnowns, seed, nSeed, sensitivity,
                    nSensitivity);
}

/* ------------------------------------------------------------------------------------------ configuration, clocks */

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
    BEGIN3("fmi3EnterConfigurationMode", S_ANY);
    LOG3(f, fmi3Error, "fmi3EnterConfigurationMode: this FMU has no structural parameters");
    return fmi3Error;
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
    BEGIN3("fmi3ExitConfigurationMode", S_ANY);
    LOG3(f, fmi3Error, "fmi3ExitConfigurationMode: this FMU has no structural parameters (never in configuration mode)");
    return fmi3Error;
}

#define NO_CLOCKS(fn)                                                                   \
    BEGIN3(fn, S_ANY);                                                                  \
    if (nvr == 0) return fmi3OK;                                                        \
    LOG3(f, fmi3Error, "%s: this FMU has no clocks (value reference %u)", fn, vr ? vr[0] : 0u); \
    return fmi3Error

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                  fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[]) {
    (void)intervals; (void)qualifiers;
    NO_CLOCKS("fmi3GetIntervalDecimal");
}
fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                   fmi3UInt64 counters[], fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[]) {
    (void)counters; (void)resolutions; (void)qualifiers;
    NO_CLOCKS("fmi3GetIntervalFraction");
}
fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 shifts[]) {
    (void)shifts;
    NO_CLOCKS("fmi3GetShiftDecimal");
}
fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                fmi3UInt64 counters[], fmi3UInt64 resolutions[]) {
    (void)counters; (void)resolutions;
    NO_CLOCKS("fmi3GetShiftFraction");
}
fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                  const fmi3Float64 intervals[]) {
    (void)intervals;
    NO_CLOCKS("fmi3SetIntervalDecimal");
}
fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                   const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) {
    (void)counters; (void)resolutions;
    NO_CLOCKS("fmi3SetIntervalFraction");
}
fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                               const fmi3Float64 shifts[]) {
    (void)shifts;
    NO_CLOCKS("fmi3SetShiftDecimal");
}
fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) {
    (void)counters; (void)resolutions;
    NO_CLOCKS("fmi3SetShiftFraction");
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) {
    BEGIN3("fmi3EvaluateDiscreteStates", S_INIT | S_EVENT | S_CONTINUOUS);
    return fmi3OK; /* no discrete states (docs/FMI3.md) */
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime) {
    BEGIN3("fmi3UpdateDiscreteStates", S_EVENT);
    ONLY_ME("fmi3UpdateDiscreteStates");
    NEED3(discreteStatesNeedUpdate && terminateSimulation && nominalsOfContinuousStatesChanged &&
          valuesOfContinuousStatesChanged && nextEventTimeDefined && nextEventTime, "fmi3UpdateDiscreteStates",
          "NULL argument");
    fmi2EventInfo info;
    fmi2Status s = fmi2NewDiscreteStates(inst, &info); /* the inputs set at the event checked and held */
    if (s > fmi2Warning) return (fmi3Status)s;
    *discreteStatesNeedUpdate = info.newDiscreteStatesNeeded != fmi2False;
    /* once terminateSimulation was returned it holds (until fmi3Reset or a restored FMU state), as in CS */
    *terminateSimulation = info.terminateSimulation != fmi2False || !isnan(f->ended);
    *nominalsOfContinuousStatesChanged = info.nominalsOfContinuousStatesChanged != fmi2False;
    *valuesOfContinuousStatesChanged = info.valuesOfContinuousStatesChanged != fmi2False;
    *nextEventTimeDefined = info.nextEventTimeDefined != fmi2False;
    *nextEventTime = info.nextEventTime;
    return (fmi3Status)s;
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime) {
    (void)activationTime;
    BEGIN3("fmi3ActivateModelPartition", S_ANY);
    LOG3(f, fmi3Error, "fmi3ActivateModelPartition (clock %u): this FMU has no Scheduled Execution interface",
         clockReference);
    return fmi3Error;
}

/* ------------------------------------------------------------------------------------------ Model Exchange */

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
    BEGIN3("fmi3EnterContinuousTimeMode", S_EVENT);
    ONLY_ME("fmi3EnterContinuousTimeMode");
    return (fmi3Status)fmi2EnterContinuousTimeMode(inst);
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation) {
    BEGIN3("fmi3CompletedIntegratorStep", S_CONTINUOUS);
    ONLY_ME("fmi3CompletedIntegratorStep");
    NEED3(enterEventMode && terminateSimulation, "fmi3CompletedIntegratorStep", "NULL argument");
    fmi2Boolean e = fmi2False, t = fmi2False;
    fmi2Status s = fmi2CompletedIntegratorStep(inst, noSetFMUStatePriorToCurrentPoint, &e, &t);
    *enterEventMode = e != fmi2False;
    if (t != fmi2False && isnan(f->ended)) f->ended = inst->time;
    *terminateSimulation = t != fmi2False || !isnan(f->ended); /* it holds once returned */
    return (fmi3Status)s;
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
    BEGIN3("fmi3SetTime", S_EVENT | S_CONTINUOUS);
    ONLY_ME("fmi3SetTime");
    return (fmi3Status)fmi2SetTime(inst, time);
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    BEGIN3("fmi3SetContinuousStates", S_CONTINUOUS);
    ONLY_ME("fmi3SetContinuousStates");
    return (fmi3Status)fmi2SetContinuousStates(inst, continuousStates, nContinuousStates);
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[], size_t nContinuousStates) {
    BEGIN3("fmi3GetContinuousStateDerivatives", S_INIT | S_EVENT | S_CONTINUOUS | S_TERMINATED);
    ONLY_ME("fmi3GetContinuousStateDerivatives");
    if (inst->state == S_INIT) { /* FMI 3.0 allows it in initialization mode: of the values set so far */
        double dx[N_STATES];
        NEED3(derivatives != NULL, "fmi3GetContinuousStateDerivatives", "derivatives is NULL");
        if (nContinuousStates != N_STATES) {
            LOG3(f, fmi3Error, "fmi3GetContinuousStateDerivatives: nContinuousStates = %zu, this FMU has %d states",
                 nContinuousStates, N_STATES);
            return fmi3Error;
        }
        if (ship_rhs(inst, "fmi3GetContinuousStateDerivatives", dx) != 0) return fmi3Error;
        memcpy(derivatives, dx, sizeof dx);
        return fmi3OK;
    }
    return (fmi3Status)fmi2GetDerivatives(inst, derivatives, nContinuousStates);
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[], size_t nEventIndicators) {
    BEGIN3("fmi3GetEventIndicators", S_INIT | S_EVENT | S_CONTINUOUS | S_TERMINATED);
    ONLY_ME("fmi3GetEventIndicators");
    if (nEventIndicators != 0) {
        LOG3(f, fmi3Error, "fmi3GetEventIndicators: nEventIndicators = %zu, this FMU has no event indicators",
             nEventIndicators);
        return fmi3Error;
    }
    (void)eventIndicators;
    return fmi3OK;
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[], size_t nContinuousStates) {
    BEGIN3("fmi3GetContinuousStates", S_INIT | S_EVENT | S_CONTINUOUS | S_TERMINATED);
    ONLY_ME("fmi3GetContinuousStates");
    if (inst->state == S_INIT) { /* FMI 3.0 allows it in initialization mode: the start state of the values so far */
        NEED3(continuousStates != NULL, "fmi3GetContinuousStates", "continuousStates is NULL");
        if (nContinuousStates != N_STATES) {
            LOG3(f, fmi3Error, "fmi3GetContinuousStates: nContinuousStates = %zu, this FMU has %d states",
                 nContinuousStates, N_STATES);
            return fmi3Error;
        }
        static const fmi3ValueReference vr[N_STATES] = {VR_u, VR_v, VR_r, VR_x, VR_y, VR_psi, VR_p, VR_phi,
                                                        VR_rudder_angle, VR_shaft_rpm};
        return (fmi3Status)fmi2GetReal(inst, vr, N_STATES, continuousStates);
    }
    return (fmi3Status)fmi2GetContinuousStates(inst, continuousStates, nContinuousStates);
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[], size_t nContinuousStates) {
    BEGIN3("fmi3GetNominalsOfContinuousStates", S_ANY);
    ONLY_ME("fmi3GetNominalsOfContinuousStates");
    return (fmi3Status)fmi2GetNominalsOfContinuousStates(inst, nominals, nContinuousStates);
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators) {
    BEGIN3("fmi3GetNumberOfEventIndicators", S_ANY);
    NEED3(nEventIndicators != NULL, "fmi3GetNumberOfEventIndicators", "nEventIndicators is NULL");
    *nEventIndicators = 0;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates) {
    BEGIN3("fmi3GetNumberOfContinuousStates", S_ANY);
    NEED3(nContinuousStates != NULL, "fmi3GetNumberOfContinuousStates", "nContinuousStates is NULL");
    *nContinuousStates = inst->type == fmi2ModelExchange ? N_STATES : 0;
    return fmi3OK;
}

/* ------------------------------------------------------------------------------------------ Co-Simulation */

fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
    BEGIN3("fmi3EnterStepMode", S_ANY);
    LOG3(f, fmi3Error, "fmi3EnterStepMode: this FMU has no event mode in Co-Simulation (hasEventMode = false): "
         "fmi3ExitInitializationMode enters step mode");
    return fmi3Error;
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                    const fmi3Int32 orders[], fmi3Float64 values[], size_t nValues) {
    (void)orders; (void)nValues;
    BEGIN3("fmi3GetOutputDerivatives", S_ANY);
    return (fmi3Status)fmi2GetRealOutputDerivatives(inst, vr, nvr, (const fmi2Integer *)orders, values);
}

/* the step a doStep can take, checked as fmi2DoStep checks it, without the simulator: 0 when only the simulation
   itself (capsize, the Froude-number limit, the substep cap) can refuse it */
static int step_args_ok(Instance *inst, double t, double H) {
    if (inst->failed || !ship_inputs_ok_now(inst)) return 0; /* the check remembered per change of the values */
    if (!(H > 0.0) || !isfinite(H) || !(fabs((inst->time + H) - inst->time - H) <= 1e-3 * H)) return 0;
    if (!(inst->time + H <= inst->stop_time + 1e-9 * ship_py_max(1.0, fabs(inst->stop_time)))) return 0;
    return fabs(t - inst->time) <= 1e-9 * ship_py_max(1.0, fabs(inst->time));
}

/* Early return (FMI 3.0 4.2.1, mightReturnEarlyFromDoStep): a step the simulation cannot complete whole is taken
   as far as it goes, in the internal steps the whole step would have taken (ship_substeps: n of h = H/n):
   - more internal steps than the cap (MAX_SUBSTEPS of h_max): the first MAX_SUBSTEPS of them, earlyReturn, and the
     host goes on from lastSuccessfulTime (the FMU's request for a communication point);
   - a capsize or the Froude-number limit in internal step k: the k before it, earlyReturn and terminateSimulation
     (the run cannot go on: the host calls fmi3Terminate; a doStep from there is refused, as in FMI 2).
   The internal steps are taken one doStep of h each, the same Runge-Kutta steps as in one doStep of H (in calm
   water to the bit; in waves the wave phasors are evaluated afresh at each instead of rotated: ~1e-15 relative). */
fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *eventHandlingNeeded,
                      fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    BEGIN3("fmi3DoStep", S_STEP_COMPLETE);
    NEED3(eventHandlingNeeded && terminateSimulation && earlyReturn && lastSuccessfulTime, "fmi3DoStep",
          "NULL argument (eventHandlingNeeded, terminateSimulation, earlyReturn and lastSuccessfulTime are outputs)");
    double t = currentCommunicationPoint, H = communicationStepSize, h_max = inst->values[VR_h_max];
    char a[40], b[40];
    if (!isnan(f->ended)) { /* FMI 3.0 4.2.1: after terminateSimulation the importer terminates */
        LOG3(f, fmi3Error, "fmi3DoStep: the run ended at t = %s s (terminateSimulation was returned): call "
             "fmi3Terminate, or fmi3Reset, or restore an FMU state to go on", ship_py_repr(f->ended, a, sizeof a));
        return fmi3Error;
    }
    *eventHandlingNeeded = fmi3False;
    *earlyReturn = fmi3False;
    *terminateSimulation = fmi3False;
    long n = 0;
    double h = 0.0;
    int early = f->early_allowed && step_args_ok(inst, t, H);
    int capped = 0; /* the step is longer than the cap: only its first part can be taken */
    if (early && !(H / h_max <= (double)MAX_SUBSTEPS && ship_substeps(H, h_max, MAX_SUBSTEPS, &n, &h) == 0)) {
        double part = (double)MAX_SUBSTEPS * h_max;
        /* the product can round up so that part / h_max exceeds the cap by an ulp: the simulator would refuse it */
        while (part / h_max > (double)MAX_SUBSTEPS) part = nextafter(part, 0.0);
        capped = 1;
        f->holding = 1; /* as for a whole step below: a refusal within the part is logged by the retry */
        f->n_held = 0;
        fmi2Status s = fmi2DoStep(inst, t, part, noSetFMUStatePriorToCurrentPoint);
        release_held(f, s <= fmi2Warning);
        inst->repeats = 0;
        *lastSuccessfulTime = inst->time;
        if (s <= fmi2Warning) {
            *earlyReturn = fmi3True;
            LOG3(f, fmi3Warning, "fmi3DoStep: the step of %s s from t = %s s needs more than %ld internal steps of "
                 "h_max: returned early at lastSuccessfulTime = %.17g s (%ld steps)", ship_py_repr(H, a, sizeof a),
                 ship_py_repr(t, b, sizeof b), MAX_SUBSTEPS, inst->time, MAX_SUBSTEPS);
            return fmi3OK;
        }
        n = 0; /* refused within the part: its internal steps one by one, below */
        if (ship_substeps(part, h_max, MAX_SUBSTEPS, &n, &h) != 0) n = 0;
    } else if (early) {
        /* the whole step first, its messages held: sent when it completes (validity warnings), dropped when it is
           refused (then retried internal step by internal step, below, which logs the reason) */
        f->holding = 1;
        f->n_held = 0;
        fmi2Status s = fmi2DoStep(inst, t, H, noSetFMUStatePriorToCurrentPoint);
        release_held(f, s <= fmi2Warning);
        inst->repeats = 0;
        *lastSuccessfulTime = inst->time;
        if (s <= fmi2Warning) return (fmi3Status)s;
    }
    if (early && n > 0) {
        long k;
        fmi2Status s = fmi2OK;
        for (k = 0; k < n; k++) {
            s = fmi2DoStep(inst, inst->time, h, noSetFMUStatePriorToCurrentPoint); /* logs the reason at the last */
            if (s > fmi2Warning) break;
        }
        *lastSuccessfulTime = inst->time;
        if (k == n && capped) { /* the capped part, step by step: still short of t + H, an early return */
            *earlyReturn = fmi3True;
            LOG3(f, fmi3Warning, "fmi3DoStep: the step of %s s from t = %s s needs more than %ld internal steps of "
                 "h_max: returned early at lastSuccessfulTime = %.17g s (%ld steps)", ship_py_repr(H, a, sizeof a),
                 ship_py_repr(t, b, sizeof b), MAX_SUBSTEPS, inst->time, n);
            return fmi3OK;
        }
        if (k == n) return (fmi3Status)s; /* whole after all (waves: the phasors evaluated afresh) */
        *earlyReturn = fmi3True;
        *terminateSimulation = fmi3True;
        inst->terminated = 1;
        f->ended = inst->time;
        LOG3(f, fmi3Warning, "fmi3DoStep: the step of %s s from t = %s s cannot be completed: returned early at "
             "lastSuccessfulTime = %.17g s after %ld of its %ld internal steps, terminateSimulation = true (call "
             "fmi3Terminate; a step from here is refused)", ship_py_repr(H, a, sizeof a), ship_py_repr(t, b, sizeof b),
             inst->time, k, n);
        return fmi3OK;
    }
    fmi2Status s = fmi2DoStep(inst, t, H, noSetFMUStatePriorToCurrentPoint);
    *lastSuccessfulTime = inst->time;
    /* a refused step keeps the state (fmi3Discard: "in the same state as before the call"); the same step again
       would be refused again: terminateSimulation, as fmi2Terminated in FMI 2 */
    if (s == fmi2Discard) *terminateSimulation = inst->terminated ? fmi3True : fmi3False;
    return (fmi3Status)s;
}
