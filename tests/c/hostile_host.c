/* A hostile plain-C FMI 2.0 host for tests/test_c_host.py: bad value references, a write to an
 * output, a NaN input, random FMU-state bytes and 60 instantiate/free cycles, then the calls every
 * host makes while cleaning up. Prints one line per check; exit 0 only if the process survived
 * and every status was the documented one.
 *
 *   hostile_host UNZIPPED_FMU_DIR GUID OUTPUT_VR
 */
#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef void *fmi2Component;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal } fmi2Status;
typedef struct {
    void (*logger)(void *, const char *, fmi2Status, const char *, const char *, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(void *, fmi2Status);
    void *componentEnvironment;
} fmi2CallbackFunctions;

static int errors_logged;
static void logger(void *env, const char *name, fmi2Status s, const char *cat, const char *msg, ...) {
    (void)env; (void)name; (void)cat;
    if (s == fmi2Error) errors_logged++;
    if (s >= fmi2Fatal) fprintf(stderr, "fatal: %s\n", msg);
}

static void *lib;
static void *sym(const char *n) {
    void *f = dlsym(lib, n);
    if (!f) { fprintf(stderr, "missing %s\n", n); exit(3); }
    return f;
}

int main(int argc, char **argv) {
    if (argc != 4) { fprintf(stderr, "usage: %s DIR GUID OUTPUT_VR\n", argv[0]); return 2; }
    char path[4096], uri[4096];
    snprintf(path, sizeof path, "%s/binaries/linux64/Ship.so", argv[1]);
    snprintf(uri, sizeof uri, "file://%s/resources", argv[1]);
    lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "dlopen: %s\n", dlerror()); return 3; }
    fmi2Component (*inst)(const char *, int, const char *, const char *, const fmi2CallbackFunctions *, int, int) =
        sym("fmi2Instantiate");
    void (*freeInst)(fmi2Component) = sym("fmi2FreeInstance");
    fmi2Status (*setup)(fmi2Component, int, double, double, int, double) = sym("fmi2SetupExperiment");
    fmi2Status (*enter)(fmi2Component) = sym("fmi2EnterInitializationMode");
    fmi2Status (*exitI)(fmi2Component) = sym("fmi2ExitInitializationMode");
    fmi2Status (*term)(fmi2Component) = sym("fmi2Terminate");
    fmi2Status (*getR)(fmi2Component, const fmi2ValueReference *, size_t, double *) = sym("fmi2GetReal");
    fmi2Status (*setR)(fmi2Component, const fmi2ValueReference *, size_t, const double *) = sym("fmi2SetReal");
    fmi2Status (*step)(fmi2Component, double, double, int) = sym("fmi2DoStep");
    fmi2Status (*deser)(fmi2Component, const char *, size_t, fmi2FMUstate *) = sym("fmi2DeSerializeFMUstate");
    fmi2Status (*setS)(fmi2Component, fmi2FMUstate) = sym("fmi2SetFMUstate");
    fmi2Status (*freeS)(fmi2Component, fmi2FMUstate *) = sym("fmi2FreeFMUstate");
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2ValueReference out = (fmi2ValueReference)atoi(argv[3]), bad = 99999, rudder = 0;
    int fails = 0;
#define EXPECT(call, want) do { fmi2Status s_ = (call); if (s_ != (want)) { \
        fprintf(stderr, "%s returned %d, expected %d\n", #call, (int)s_, (int)(want)); fails++; } } while (0)
    for (int k = 0; k < 60; k++) {
        fmi2Component c = inst("hostile", 1, argv[2], uri, &cb, 0, 1);
        if (!c) { fprintf(stderr, "instantiate %d failed\n", k); return 1; }
        EXPECT(setup(c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        EXPECT(enter(c), fmi2OK);
        EXPECT(exitI(c), fmi2OK);
        if (k % 20 == 0) {
            double v = 0.0, nan = NAN, one = 1.0;
            char junk[512];
            for (size_t i = 0; i < sizeof junk; i++) junk[i] = (char)(rand() & 0xff);
            EXPECT(getR(c, &bad, 1, &v), fmi2OK);
            if (!isnan(v)) { fprintf(stderr, "unknown vr gave %g, not NaN\n", v); fails++; }
            EXPECT(setR(c, &out, 1, &one), fmi2OK);
            EXPECT(setR(c, &rudder, 1, &nan), fmi2OK);
            EXPECT(step(c, 0.0, 1.0, 1), fmi2Discard);
            fmi2FMUstate st = NULL;
            EXPECT(deser(c, junk, sizeof junk, &st), fmi2OK);
            EXPECT(setS(c, st), fmi2OK);
            EXPECT(freeS(c, &st), fmi2OK);
            EXPECT(setR(c, &rudder, 1, &one), fmi2OK);
        }
        EXPECT(step(c, 0.0, 1.0, 1), fmi2OK);
        double x = NAN;
        EXPECT(getR(c, &out, 1, &x), fmi2OK);
        if (!(x > 0.0 && x < 20.0)) { fprintf(stderr, "x = %g after 1 s\n", x); fails++; }
        EXPECT(term(c), fmi2OK);
        freeInst(c);
    }
    printf("errors logged %d, failures %d\n", errors_logged, fails);
    return fails ? 1 : 0;
}
