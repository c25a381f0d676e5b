/* A hostile plain-C FMI 3.0 host for tests/test_fmi3_hostile.py: NULL and freed instances, calls out of order,
 * bad value references and sizes, NULL arrays, NaN inputs and states, random, truncated and corrupted FMU-state
 * bytes, freed states, early return and the calls after it, 60 instantiate/free cycles. One line per check
 * ("ok <what>" or "FAIL <what>: ..."); exit 0 only if the process survived, every status was the documented one
 * and every refusal was logged. Built against the FMU's own sources/fmi3/ headers.
 *
 *   hostile_host_fmi3 LIBRARY INSTANTIATION_TOKEN
 */
#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3FunctionTypes.h"

static int logged, failures;
static char last[4096];
static void logMessage(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message) {
    (void)env; (void)category;
    if (status >= fmi3Discard) logged++;
    snprintf(last, sizeof last, "%s", message ? message : "(null)");
}

static void *lib;
static void *sym(const char *n) {
    void *f = dlsym(lib, n);
    if (!f) { fprintf(stderr, "missing %s\n", n); exit(3); }
    return f;
}
#define F(name) static fmi3##name##TYPE *name
F(InstantiateCoSimulation); F(InstantiateModelExchange); F(FreeInstance); F(EnterInitializationMode);
F(ExitInitializationMode); F(Terminate); F(Reset); F(GetFloat64); F(SetFloat64); F(GetInt32); F(SetBoolean);
F(DoStep); F(GetFMUState); F(SetFMUState); F(FreeFMUState); F(SerializedFMUStateSize); F(SerializeFMUState);
F(DeserializeFMUState); F(UpdateDiscreteStates); F(EnterContinuousTimeMode); F(SetContinuousStates);
F(GetContinuousStateDerivatives); F(GetEventIndicators); F(EnterEventMode); F(SetTime); F(SetDebugLogging);
F(GetBoolean); F(SetInt32); F(GetContinuousStates); F(GetNominalsOfContinuousStates); F(GetNumberOfContinuousStates);
F(CompletedIntegratorStep); F(GetDirectionalDerivative); F(GetAdjointDerivative);

/* status s expected e, and (for a refusal) a new log line */
static void expect(const char *what, fmi3Status s, fmi3Status e) {
    static int before;
    int line = e < fmi3Discard || logged > before;
    if (s == e && line) printf("ok %s\n", what);
    else { printf("FAIL %s: status %d (expected %d)%s\n", what, (int)s, (int)e, line ? "" : ", no log line"); failures++; }
    before = logged;
    fflush(stdout);
}

static const char *token;
static fmi3Instance cs(int early) {
    return InstantiateCoSimulation("hostile", token, NULL, fmi3False, fmi3False, fmi3False, early, NULL, 0, NULL,
                                   logMessage, NULL);
}

int main(int argc, char **argv) {
    if (argc != 3) { fprintf(stderr, "usage: %s LIBRARY TOKEN\n", argv[0]); return 2; }
    token = argv[2];
    lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "dlopen: %s\n", dlerror()); return 3; }
#define L(name) name = (fmi3##name##TYPE *)sym("fmi3" #name)
    L(InstantiateCoSimulation); L(InstantiateModelExchange); L(FreeInstance); L(EnterInitializationMode);
    L(ExitInitializationMode); L(Terminate); L(Reset); L(GetFloat64); L(SetFloat64); L(GetInt32); L(SetBoolean);
    L(DoStep); L(GetFMUState); L(SetFMUState); L(FreeFMUState); L(SerializedFMUStateSize); L(SerializeFMUState);
    L(DeserializeFMUState); L(UpdateDiscreteStates); L(EnterContinuousTimeMode); L(SetContinuousStates);
    L(GetContinuousStateDerivatives); L(GetEventIndicators); L(EnterEventMode); L(SetTime); L(SetDebugLogging);
    L(GetBoolean); L(SetInt32); L(GetContinuousStates); L(GetNominalsOfContinuousStates); L(GetNumberOfContinuousStates);
    L(CompletedIntegratorStep); L(GetDirectionalDerivative); L(GetAdjointDerivative);
    const fmi3ValueReference VR_RUDDER = 0, VR_GM = 2, VR_K = 5, VR_X = 7, VR_BAD = 100000;
    fmi3Boolean ev, term, early;
    fmi3Float64 t_last, v[4] = {0};

    /* NULL instance: refused, nothing read (and no instance to log for) */
    int nul = DoStep(NULL, 0.0, 1.0, fmi3True, &ev, &term, &early, &t_last) == fmi3Error &&
              GetFloat64(NULL, &VR_X, 1, v, 1) == fmi3Error;
    FreeInstance(NULL);
    printf("%s NULL instance\n", nul ? "ok" : "FAIL");
    failures += !nul;
    /* wrong token: no instance, a log line */
    int before = logged;
    fmi3Instance bad = InstantiateCoSimulation("x", "{00000000-0000-0000-0000-000000000000}", NULL, fmi3False,
                                               fmi3False, fmi3False, fmi3False, NULL, 0, NULL, logMessage, NULL);
    int named = strstr(last, "fmi3InstantiateCoSimulation: instantiationToken {00000000-") == last;
    printf("%s wrong token\n", bad == NULL && logged > before && named ? "ok" : "FAIL");
    failures += !(bad == NULL && logged > before && named);
    bad = InstantiateModelExchange("x", NULL, NULL, fmi3False, fmi3False, NULL, logMessage);
    named = strstr(last, "fmi3InstantiateModelExchange: instantiationToken NULL does not match") == last;
    printf("%s NULL token\n", bad == NULL && named ? "ok" : "FAIL");
    failures += !(bad == NULL && named);
    bad = InstantiateCoSimulation("x", token, NULL, fmi3False, fmi3False, fmi3True, fmi3False, NULL, 0, NULL,
                                  logMessage, NULL);
    printf("%s eventModeUsed refused\n", bad == NULL ? "ok" : "FAIL");
    failures += bad != NULL;

    fmi3Instance c = cs(1);
    if (!c) { printf("FAIL instantiate\n"); return 1; }
    /* out of order */
    expect("doStep before initialisation", DoStep(c, 0.0, 1.0, fmi3True, &ev, &term, &early, &t_last), fmi3Error);
    expect("get in instantiated", GetFloat64(c, &VR_X, 1, v, 1), fmi3Error);
    expect("exit before enter", ExitInitializationMode(c), fmi3Error);
    expect("updateDiscreteStates on CS", UpdateDiscreteStates(c, &ev, &ev, &ev, &ev, &ev, v), fmi3Error);
    expect("enter init", EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3False, 0.0), fmi3OK);
    expect("enter init twice", EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3False, 0.0), fmi3Error);
    expect("exit init", ExitInitializationMode(c), fmi3OK);
    expect("enterEventMode on CS", EnterEventMode(c), fmi3Error);
    expect("continuous-time mode on CS", EnterContinuousTimeMode(c), fmi3Error);
    /* bad references, sizes, NULL arrays */
    expect("bad value reference", GetFloat64(c, &VR_BAD, 1, v, 1), fmi3Error);
    expect("nValues mismatch", GetFloat64(c, &VR_X, 1, v, 2), fmi3Error);
    expect("NULL values", GetFloat64(c, &VR_X, 1, NULL, 1), fmi3Error);
    expect("NULL value references", GetFloat64(c, NULL, 1, v, 1), fmi3Error);
    expect("Int32 of a Float64", GetInt32(c, &VR_X, 1, (fmi3Int32 *)v, 1), fmi3Error);
    expect("set an output", SetFloat64(c, &VR_X, 1, v, 1), fmi3Error);
    fmi3Boolean b = fmi3True;
    expect("Boolean to a Float64", SetBoolean(c, &VR_RUDDER, 1, &b, 1), fmi3Error);
    expect("doStep NULL outputs", DoStep(c, 0.0, 1.0, fmi3True, NULL, &term, &early, &t_last), fmi3Error);
    /* NULL for every pointer argument a host may get wrong: refused with a line, nothing written */
    fmi3ValueReference VR_ROLL = 19, VR_STEADY = 27;
    expect("NULL categories", SetDebugLogging(c, fmi3True, 1, NULL), fmi3Error);
    expect("NULL Boolean values", GetBoolean(c, &VR_STEADY, 1, NULL, 1), fmi3Error);
    {   /* a Boolean's byte that is neither 0 nor 1 (a host's ctypes byte): true, no invalid bool load */
        unsigned char two = 2;
        fmi3Boolean back = fmi3False;
        fmi3Instance c2 = cs(0);
        expect("Boolean byte 2 set", SetBoolean(c2, &VR_STEADY, 1, (const fmi3Boolean *)&two, 1), fmi3OK);
        expect("... initialisation", EnterInitializationMode(c2, fmi3False, 0.0, 0.0, fmi3False, 0.0), fmi3OK);
        expect("Boolean byte 2 read back", GetBoolean(c2, &VR_STEADY, 1, &back, 1), fmi3OK);
        expect("... is true", back == fmi3True ? fmi3OK : fmi3Error, fmi3OK);
        FreeInstance(c2);
    }
    expect("NULL Int32 values", SetInt32(c, &VR_ROLL, 1, NULL, 1), fmi3Error);
    expect("NULL Float64 values to set", SetFloat64(c, &VR_RUDDER, 1, NULL, 1), fmi3Error);
    expect("NULL FMU-state handle", GetFMUState(c, NULL), fmi3Error);
    expect("NULL state size", SerializedFMUStateSize(c, NULL, NULL), fmi3Error);
    expect("NULL bytes to deserialize", DeserializeFMUState(c, NULL, 100, NULL), fmi3Error);
    expect("NULL number of states", GetNumberOfContinuousStates(c, NULL), fmi3Error);
    /* directional derivatives in Co-Simulation: x at the communication point does not move with an input set since */
    v[0] = 1.0; v[1] = 5.0;
    expect("directional derivative of x by the rudder (CS)",
           GetDirectionalDerivative(c, &VR_X, 1, &VR_RUDDER, 1, v, 1, v + 1, 1), fmi3OK);
    expect("... is 0", v[1] == 0.0 ? fmi3OK : fmi3Error, fmi3OK);
    expect("directional derivative, nSeed lies", GetDirectionalDerivative(c, &VR_X, 1, &VR_RUDDER, 1, v, 2, v + 1, 1),
           fmi3Error);
    expect("adjoint derivative, nSensitivity lies", GetAdjointDerivative(c, &VR_X, 1, &VR_RUDDER, 1, v, 1, v + 1, 2),
           fmi3Error);
    expect("directional derivative, NULL seed", GetDirectionalDerivative(c, &VR_X, 1, &VR_RUDDER, 1, NULL, 1, v + 1, 1),
           fmi3Error);
    expect("directional derivative by a state in CS", GetDirectionalDerivative(c, &VR_X, 1, &VR_X, 1, v, 1, v + 1, 1),
           fmi3Error);
    v[0] = v[1] = 0.0;
    /* a NaN input: the step refused whole (not an early return), the state kept */
    double nan = NAN;
    expect("set NaN rudder", SetFloat64(c, &VR_RUDDER, 1, &nan, 1), fmi3OK);
    expect("doStep with NaN", DoStep(c, 0.0, 1.0, fmi3True, &ev, &term, &early, &t_last), fmi3Discard);
    v[0] = 0.1;
    expect("good rudder", SetFloat64(c, &VR_RUDDER, 1, v, 1), fmi3OK);
    expect("doStep negative", DoStep(c, 0.0, -1.0, fmi3True, &ev, &term, &early, &t_last), fmi3Discard);
    expect("doStep wrong time", DoStep(c, 5.0, 1.0, fmi3True, &ev, &term, &early, &t_last), fmi3Discard);
    expect("doStep", DoStep(c, 0.0, 1.0, fmi3True, &ev, &term, &early, &t_last), fmi3OK);
    /* FMU states: random, truncated, corrupted, freed twice */
    fmi3FMUState s = NULL, r = NULL;
    size_t n = 0;
    expect("get state", GetFMUState(c, &s), fmi3OK);
    expect("state size", SerializedFMUStateSize(c, s, &n), fmi3OK);
    unsigned char *blob = malloc(n), *junk = malloc(n);
    expect("serialize", SerializeFMUState(c, s, blob, n), fmi3OK);
    expect("serialize short buffer", SerializeFMUState(c, s, blob, n / 2), fmi3Error);
    srand(7);
    for (size_t i = 0; i < n; i++) junk[i] = (unsigned char)rand();
    expect("deserialize random bytes", DeserializeFMUState(c, junk, n, &r), fmi3Error);
    expect("deserialize truncated", DeserializeFMUState(c, blob, n - 1, &r), fmi3Error);
    memcpy(junk, blob, n);
    junk[n / 2] ^= 0x40;
    expect("deserialize one bit flipped", DeserializeFMUState(c, junk, n, &r), fmi3Error);
    expect("deserialize good", DeserializeFMUState(c, blob, n, &r), fmi3OK);
    expect("set restored", SetFMUState(c, r), fmi3OK);
    expect("set foreign pointer", SetFMUState(c, (fmi3FMUState)junk), fmi3Error);
    expect("free", FreeFMUState(c, &r), fmi3OK);
    expect("free NULL handle again", FreeFMUState(c, &r), fmi3OK); /* *r is NULL now: nothing to free */
    fmi3FMUState again = s;
    expect("free", FreeFMUState(c, &s), fmi3OK);
    expect("set freed", SetFMUState(c, again), fmi3Error);
    expect("free NULL pointer", FreeFMUState(c, NULL), fmi3Error);
    free(blob); free(junk);
    /* early return at a capsize, then refused, then terminate */
    double heel[2] = {0.05, 2e9};
    fmi3ValueReference hv[2] = {VR_GM, VR_K};
    expect("heeling moment", SetFloat64(c, hv, 2, heel, 2), fmi3OK);
    expect("doStep to a capsize", DoStep(c, 1.0, 10.0, fmi3True, &ev, &term, &early, &t_last), fmi3OK);
    printf("%s early return (%d %d, %.3f s)\n", early && term && t_last > 1.0 && t_last < 11.0 ? "ok" : "FAIL",
           early, term, t_last);
    failures += !(early && term && t_last > 1.0 && t_last < 11.0);
    expect("doStep after terminateSimulation", DoStep(c, t_last, 1.0, fmi3True, &ev, &term, &early, &t_last),
           fmi3Error);
    expect("terminate", Terminate(c), fmi3OK);
    expect("terminate twice", Terminate(c), fmi3Error);
    expect("reset", Reset(c), fmi3OK);
    FreeInstance(c);

    /* Model Exchange: bad states and sizes */
    fmi3Instance m = InstantiateModelExchange("me", token, NULL, fmi3False, fmi3False, NULL, logMessage);
    double x[10] = {0}, dx[10];
    expect("ME enter init", EnterInitializationMode(m, fmi3False, 0.0, 0.0, fmi3False, 0.0), fmi3OK);
    expect("ME exit init", ExitInitializationMode(m), fmi3OK);
    expect("ME event update", UpdateDiscreteStates(m, &ev, &term, &ev, &ev, &ev, v), fmi3OK);
    expect("ME continuous", EnterContinuousTimeMode(m), fmi3OK);
    x[0] = NAN;
    expect("ME NaN state", SetContinuousStates(m, x, 10), fmi3Error);
    expect("ME wrong nx", GetContinuousStateDerivatives(m, dx, 3), fmi3Error);
    expect("ME event indicators", GetEventIndicators(m, dx, 1), fmi3Error);
    expect("ME time NaN", SetTime(m, NAN), fmi3Error);
    expect("ME derivatives", GetContinuousStateDerivatives(m, dx, 10), fmi3OK);
    expect("ME NULL states", GetContinuousStates(m, NULL, 10), fmi3Error);
    expect("ME NULL nominals", GetNominalsOfContinuousStates(m, NULL, 10), fmi3Error);
    expect("ME NULL derivatives", GetContinuousStateDerivatives(m, NULL, 10), fmi3Error);
    expect("ME NULL event flags", CompletedIntegratorStep(m, fmi3True, NULL, NULL), fmi3Error);
    expect("ME NULL update flags", EnterEventMode(m), fmi3OK);
    expect("ME NULL update flags", UpdateDiscreteStates(m, NULL, NULL, NULL, NULL, NULL, NULL), fmi3Error);
    FreeInstance(m); /* (a freed handle again is the host's undefined behaviour: not tried, ASan would see it) */

    for (int i = 0; i < 60; i++) {
        fmi3Instance k = cs(i & 1);
        if (!k) { printf("FAIL cycle %d\n", i); failures++; break; }
        EnterInitializationMode(k, fmi3False, 0.0, 0.0, fmi3False, 0.0);
        ExitInitializationMode(k);
        DoStep(k, 0.0, 0.5, fmi3True, &ev, &term, &early, &t_last);
        FreeInstance(k);
    }
    printf("ok 60 cycles\nend %d\n", failures);
    dlclose(lib);
    return failures ? 1 : 0;
}
