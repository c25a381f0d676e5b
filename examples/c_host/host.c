/* A minimal FMI 2.0 co-simulation host in plain C, for shipfmu's dist/ship.fmu (or any FMI 2.0 CS FMU).
 *
 *   host UNZIPPED_FMU_DIR GUID STOP_TIME STEP RUDDER_VR RUDDER_RAD OUT_VR... > out.csv
 *   host -s VR=VALUE ... (before the others, repeatable): set the Real VR to VALUE in initialisation mode
 *                                         (a parameter or start value, e.g. the sea state wave_Hs)
 *   host -t K UNZIPPED_FMU_DIR GUID ...   timing: getReal of the outputs after every K-th doStep (0: none),
 *                                         no CSV rows; prints "# timed: ..." and the last row per instance,
 *                                         "# second instance" between them (the step loop's wall time,
 *                                         process start and instantiation excluded)
 *
 * Loads binaries/linux64/<modelIdentifier>.so (read from modelDescription.xml) with dlopen, or, built
 * for Windows (e.g. zig cc -target x86_64-windows-gnu), binaries/win64/<modelIdentifier>.dll with LoadLibrary,
 * steps at a fixed communication step and prints one CSV: a header (time and the outputs' names from
 * modelDescription.xml), then time and the requested outputs every 10 s (every step when STEP is longer).
 * It then frees the instance and runs a second one, which must give the same rows to the last bit (one
 * line on stderr and exit 1 if not; the CSV holds the first run only). STOP must be a
 * finite number >= 0 and STEP one > 0, at most 1e9 steps of it in STOP: anything else is one line, exit 2.
 * The FMI 2.0 types are declared here
 * from the standard's definitions; a pythonfmu FMU needs libpython in the process (see README),
 * the native FMU (dist/ship-native.fmu) needs nothing.
 */
#ifndef _WIN32
#define _POSIX_C_SOURCE 200809L /* clock_gettime */
#endif
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _WIN32
#include <windows.h>
#define PLATFORM "win64"
#define SUFFIX ".dll"
typedef HMODULE lib_t;
static lib_t lib_open(const char *path) { return LoadLibraryA(path); }
static void *lib_sym(lib_t lib, const char *name) {
    FARPROC f = GetProcAddress(lib, name);
    void *p;
    memcpy(&p, &f, sizeof p); /* a function pointer as data, without a cast warning */
    return p;
}
static void lib_close(lib_t lib) { FreeLibrary(lib); }
static const char *lib_error(void) {
    static char text[64];
    snprintf(text, sizeof text, "Windows error %lu", (unsigned long)GetLastError());
    return text;
}
static double now_s(void) {
    LARGE_INTEGER f, c;
    QueryPerformanceFrequency(&f);
    QueryPerformanceCounter(&c);
    return (double)c.QuadPart / (double)f.QuadPart;
}
#else
#include <time.h>
#include <dlfcn.h>
#define PLATFORM "linux64"
#define SUFFIX ".so"
typedef void *lib_t;
static lib_t lib_open(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *lib_sym(lib_t lib, const char *name) { return dlsym(lib, name); }
static void lib_close(lib_t lib) { dlclose(lib); }
static const char *lib_error(void) { return dlerror(); }
static double now_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}
#endif

typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Boolean;
typedef const char *fmi2String;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef struct {
    void (*logger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

typedef fmi2Component (*Instantiate_t)(fmi2String, fmi2Type, fmi2String, fmi2String,
                                       const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);
typedef void (*FreeInstance_t)(fmi2Component);
typedef fmi2Status (*SetupExperiment_t)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real);
typedef fmi2Status (*Simple_t)(fmi2Component);
typedef fmi2Status (*SetReal_t)(fmi2Component, const fmi2ValueReference[], size_t, const fmi2Real[]);
typedef fmi2Status (*GetReal_t)(fmi2Component, const fmi2ValueReference[], size_t, fmi2Real[]);
typedef fmi2Status (*DoStep_t)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)env;
    fprintf(stderr, "[%s] status %d %s: %s\n", name, (int)status, category ? category : "", message);
}

static void *sym(lib_t lib, const char *name) {
    void *f = lib_sym(lib, name);
    if (!f) { fprintf(stderr, "missing symbol %s: %s\n", name, lib_error()); exit(3); }
    return f;
}

#define CHECK(call) do { fmi2Status s_ = (call); if (s_ > fmi2Warning) { \
    fprintf(stderr, "%s failed with status %d\n", #call, (int)s_); return 1; } } while (0)

#define MAX_STARTS 32
static fmi2ValueReference start_vr[MAX_STARTS];
static fmi2Real start_value[MAX_STARTS];
static size_t n_starts;

/* One instance's run. The CSV run: with `check` 0 it prints each row and keeps it in rows[]; with `check` 1 it
 * prints nothing and compares each row with rows[] (*same becomes 0 at the first difference). */
static int run(lib_t lib, const char *dir, const char *guid, double stop, double h, fmi2ValueReference rvr,
               double rudder, const fmi2ValueReference *ovr, size_t nout, long timed_every, double *rows, int check,
               int *same) {
    Instantiate_t instantiate = (Instantiate_t)sym(lib, "fmi2Instantiate");
    FreeInstance_t freeInstance = (FreeInstance_t)sym(lib, "fmi2FreeInstance");
    SetupExperiment_t setup = (SetupExperiment_t)sym(lib, "fmi2SetupExperiment");
    Simple_t enterInit = (Simple_t)sym(lib, "fmi2EnterInitializationMode");
    Simple_t exitInit = (Simple_t)sym(lib, "fmi2ExitInitializationMode");
    Simple_t terminate = (Simple_t)sym(lib, "fmi2Terminate");
    SetReal_t setReal = (SetReal_t)sym(lib, "fmi2SetReal");
    GetReal_t getReal = (GetReal_t)sym(lib, "fmi2GetReal");
    DoStep_t doStep = (DoStep_t)sym(lib, "fmi2DoStep");

    char uri[4096];
    snprintf(uri, sizeof uri, "file://%s/resources", dir);
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c = instantiate("c_host", fmi2CoSimulation, guid, uri, &cb, 0, 1);
    if (!c) { fprintf(stderr, "fmi2Instantiate failed\n"); return 1; }
    CHECK(setup(c, 0, 0.0, 0.0, 1, stop));
    CHECK(enterInit(c));
    if (n_starts) CHECK(setReal(c, start_vr, n_starts, start_value));
    CHECK(exitInit(c));
    CHECK(setReal(c, &rvr, 1, &rudder));
    fmi2Real *v = malloc(nout * sizeof *v);
    long n = (long)(stop / h + 0.5), every = (long)(10.0 / h + 0.5);
    if (every < 1) every = 1; /* a step over 20 s: a row after every step (10 / h rounds to 0) */
    if (timed_every >= 0) { /* the timing loop: nothing but doStep and getReal */
        double t0 = now_s();
        for (long k = 0; k < n; k++) {
            CHECK(doStep(c, k * h, h, 1));
            if (timed_every > 0 && (k + 1) % timed_every == 0) CHECK(getReal(c, ovr, nout, v));
        }
        double dt = now_s() - t0;
        CHECK(getReal(c, ovr, nout, v));
        printf("# timed: %ld doSteps of %g s, getReal of %zu outputs every %ld: %.9f s, %.4f us per doStep\n", n, h,
               nout, timed_every, dt, dt / (double)n * 1e6);
        printf("%.10g", n * h);
        for (size_t i = 0; i < nout; i++) printf(",%.17g", v[i]);
        printf("\n");
    } else {
        for (long k = 0; k <= n; k++) {
            if (k % every == 0) {
                CHECK(getReal(c, ovr, nout, v));
                double *row = rows + (size_t)(k / every) * nout;
                if (check) {
                    if (memcmp(row, v, nout * sizeof *v) != 0) *same = 0;
                } else {
                    memcpy(row, v, nout * sizeof *v);
                    printf("%.10g", k * h);
                    for (size_t i = 0; i < nout; i++) printf(",%.17g", v[i]);
                    printf("\n");
                }
            }
            if (k < n) CHECK(doStep(c, k * h, h, 1));
        }
    }
    free(v);
    CHECK(terminate(c));
    freeInstance(c);
    return 0;
}

/* the most communication steps a run may take (STOP / STEP) */
#define MAX_STEPS 1e9

/* `text` as a finite double in *v: the whole text a number (atof made "abc" 0, and a 0 step divided by zero) */
static int real_arg(const char *text, double *v) {
    char *end;
    errno = 0;
    *v = strtod(text, &end);
    return end != text && *end == '\0' && errno == 0 && isfinite(*v);
}

/* The name of the variable with value reference `vr` in modelDescription.xml's text (into name[256]), else
 * "vr<N>". */
static void var_name(const char *xml, fmi2ValueReference vr, char *name) {
    char want[64];
    snprintf(want, sizeof want, " valueReference=\"%u\"", vr);
    for (const char *p = xml ? strstr(xml, "<ScalarVariable ") : NULL; p; p = strstr(p + 1, "<ScalarVariable ")) {
        const char *end = strchr(p, '>'), *at = strstr(p, want), *n = strstr(p, " name=\"");
        if (end && at && at < end && n && n < end && sscanf(n + 7, "%255[^\"]", name) == 1) return;
    }
    snprintf(name, 256, "vr%u", vr);
}

static int bad_arg(const char *name, const char *text, const char *what) {
    fprintf(stderr, "host: %s %s: must be %s\n", name, text, what);
    return 2;
}

int main(int argc, char **argv) {
    long timed_every = -1;
    while (argc > 2 && strcmp(argv[1], "-s") == 0) {
        unsigned vr;
        char eq[2];
        double x;
        if (n_starts == MAX_STARTS || sscanf(argv[2], "%u%1[=]", &vr, eq) != 2 ||
            !real_arg(strchr(argv[2], '=') + 1, &x))
            return bad_arg("-s", argv[2], "VR=VALUE, a value reference and a finite number (at most 32 of them)");
        start_vr[n_starts] = (fmi2ValueReference)vr;
        start_value[n_starts++] = x;
        argv += 2;
        argc -= 2;
    }
    if (argc > 2 && strcmp(argv[1], "-t") == 0) {
        timed_every = atol(argv[2]);
        argv += 2;
        argc -= 2;
    }
    if (argc < 8 || timed_every < -1) {
        fprintf(stderr, "usage: %s [-s VR=VALUE]... [-t K] DIR GUID STOP STEP RUDDER_VR RUDDER_RAD OUT_VR...\n", argv[0]);
        return 2;
    }
    const char *dir = argv[1], *guid = argv[2];
    double stop, h, rudder;
    if (!real_arg(argv[3], &stop) || stop < 0.0) return bad_arg("STOP", argv[3], "a finite number >= 0 [s]");
    if (!real_arg(argv[4], &h) || !(h > 0.0)) return bad_arg("STEP", argv[4], "a finite number > 0 [s]");
    if (stop / h > MAX_STEPS) return bad_arg("STEP", argv[4], "at most 1e9 steps in STOP");
    if (!real_arg(argv[6], &rudder)) return bad_arg("RUDDER_RAD", argv[6], "a finite number [rad]");
    fmi2ValueReference rvr = (fmi2ValueReference)atoi(argv[5]);
    size_t nout = (size_t)(argc - 7);
    fmi2ValueReference *ovr = malloc(nout * sizeof *ovr);
    for (size_t i = 0; i < nout; i++) ovr[i] = (fmi2ValueReference)atoi(argv[7 + i]);
    /* the binary is binaries/<platform>/<modelIdentifier>.<so|dll>: Ship for dist/ship.fmu, ShipNative for the
     * native FMU */
    char md[4096], id[256] = "Ship", so[4096];
    snprintf(md, sizeof md, "%s/modelDescription.xml", dir);
    FILE *f = fopen(md, "rb");
    static char xml[1 << 20];
    int have_xml = 0;
    if (f) {
        size_t n = fread(xml, 1, sizeof xml - 1, f);
        xml[n] = '\0';
        fclose(f);
        have_xml = 1;
        const char *p = strstr(xml, "modelIdentifier=\"");
        if (p && sscanf(p + 17, "%255[^\"]", id) != 1) strcpy(id, "Ship");
    }
    snprintf(so, sizeof so, "%s/binaries/" PLATFORM "/%s" SUFFIX, dir, id);
    lib_t lib = lib_open(so);
    if (!lib) { fprintf(stderr, "cannot load %s: %s\n", so, lib_error()); return 1; }
    /* first instance: run and print; second instance after freeing the first: the timing run prints again, the
     * CSV run compares its rows with the first's */
    long n = (long)(stop / h + 0.5), every = (long)(10.0 / h + 0.5);
    if (every < 1) every = 1;
    double *rows = NULL;
    if (timed_every < 0) {
        rows = malloc(((size_t)(n / every) + 1) * nout * sizeof *rows);
        if (!rows) { fprintf(stderr, "host: no memory for %ld rows\n", n / every + 1); return 1; }
        printf("time");
        for (size_t i = 0; i < nout; i++) {
            char name[256];
            var_name(have_xml ? xml : NULL, ovr[i], name);
            printf(",%s", name);
        }
        printf("\n");
    }
    int same = 1;
    if (run(lib, dir, guid, stop, h, rvr, rudder, ovr, nout, timed_every, rows, 0, &same)) return 1;
    if (timed_every >= 0) printf("# second instance\n");
    fflush(stdout);
    if (run(lib, dir, guid, stop, h, rvr, rudder, ovr, nout, timed_every, rows, 1, &same)) return 1;
    if (!same) {
        fprintf(stderr, "host: a second instance, after freeing the first, gave other values than the first\n");
        return 1;
    }
    free(rows);
    lib_close(lib);
    free(ovr);
    return 0;
}
