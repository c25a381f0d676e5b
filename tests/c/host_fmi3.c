/* A plain C FMI 3.0 Co-Simulation host, for Linux (dlopen) and Windows (LoadLibrary; built with zig cc and run under
 * wine by tests/test_fmi3_hosts.py): one input held, N steps of H, the given outputs every 1 s of simulated time
 * as CSV with 17 significant digits.
 *
 *   host_fmi3 LIBRARY TOKEN STOP H INPUT_VR INPUT_VALUE OUTPUT_VR...
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3FunctionTypes.h"

#ifdef _WIN32
#include <windows.h>
static void *open_lib(const char *p) { return (void *)LoadLibraryA(p); }
static void *sym_of(void *lib, const char *n) { return (void *)GetProcAddress((HMODULE)lib, n); }
#else
#include <dlfcn.h>
static void *open_lib(const char *p) { return dlopen(p, RTLD_NOW | RTLD_LOCAL); }
static void *sym_of(void *lib, const char *n) { return dlsym(lib, n); }
#endif

static void logMessage(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message) {
    (void)env;
    fprintf(stderr, "[%d %s] %s\n", (int)status, category, message);
}

static void *lib;
static void *sym(const char *n) {
    void *f = sym_of(lib, n);
    if (!f) { fprintf(stderr, "missing %s\n", n); exit(3); }
    return f;
}

int main(int argc, char **argv) {
    if (argc < 8) { fprintf(stderr, "usage: %s LIBRARY TOKEN STOP H INPUT_VR INPUT_VALUE OUTPUT_VR...\n", argv[0]); return 2; }
    lib = open_lib(argv[1]);
    if (!lib) { fprintf(stderr, "cannot load %s\n", argv[1]); return 3; }
    fmi3InstantiateCoSimulationTYPE *inst = (fmi3InstantiateCoSimulationTYPE *)sym("fmi3InstantiateCoSimulation");
    fmi3EnterInitializationModeTYPE *enter = (fmi3EnterInitializationModeTYPE *)sym("fmi3EnterInitializationMode");
    fmi3ExitInitializationModeTYPE *exitI = (fmi3ExitInitializationModeTYPE *)sym("fmi3ExitInitializationMode");
    fmi3SetFloat64TYPE *set = (fmi3SetFloat64TYPE *)sym("fmi3SetFloat64");
    fmi3GetFloat64TYPE *get = (fmi3GetFloat64TYPE *)sym("fmi3GetFloat64");
    fmi3DoStepTYPE *step = (fmi3DoStepTYPE *)sym("fmi3DoStep");
    fmi3TerminateTYPE *term = (fmi3TerminateTYPE *)sym("fmi3Terminate");
    fmi3FreeInstanceTYPE *freeI = (fmi3FreeInstanceTYPE *)sym("fmi3FreeInstance");
    double stop = atof(argv[3]), H = atof(argv[4]), u = atof(argv[6]);
    fmi3ValueReference in = (fmi3ValueReference)atoi(argv[5]), out[64];
    int nout = argc - 7;
    if (nout > 64) return 2;
    for (int i = 0; i < nout; i++) out[i] = (fmi3ValueReference)atoi(argv[7 + i]);
    fmi3Instance c = inst("host", argv[2], NULL, fmi3False, fmi3False, fmi3False, fmi3False, NULL, 0, NULL, logMessage,
                          NULL);
    if (!c) { fprintf(stderr, "instantiation failed\n"); return 1; }
    if (enter(c, fmi3False, 0.0, 0.0, fmi3True, stop) != fmi3OK || exitI(c) != fmi3OK || set(c, &in, 1, &u, 1) != fmi3OK)
        return 1;
    long n = (long)(stop / H + 0.5), per = (long)(1.0 / H + 0.5);
    double v[64];
    printf("time");
    for (int i = 0; i < nout; i++) printf(",%u", out[i]);
    printf("\n");
    for (long k = 0; k <= n; k++) {
        if (k % per == 0) {
            if (get(c, out, (size_t)nout, v, (size_t)nout) != fmi3OK) return 1;
            printf("%.17g", (double)k * H);
            for (int i = 0; i < nout; i++) printf(",%.17g", v[i]);
            printf("\n");
        }
        if (k == n) break;
        fmi3Boolean ev, te, er;
        double last;
        if (step(c, (double)k * H, H, fmi3True, &ev, &te, &er, &last) != fmi3OK) return 1;
    }
    term(c);
    freeI(c);
    return 0;
}
