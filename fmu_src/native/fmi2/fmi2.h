/* The internal header of the FMI 2.0 layer (the .c files of fmi2/) over the C core (../model/): the instance, its state
 * machine, and what the files of the layer share. Nothing here is exported: the functions are ship_* and of
 * hidden visibility (GCC/Clang, ELF and Mach-O); only the fmi2* functions of fmi2Functions.h are
 * (FMI2_Export).
 *
 * The layer (the C counterpart of shipfmu/fmu/slave.py) is split by concern:
 *   instance.c   the state machine, logging, fmi2Instantiate / fmi2FreeInstance, initialisation, reset
 *   variables.c  get and set of variables, their checks, the outputs and the derivatives
 *   states.c     FMU states: get / set / free / serialize / deserialize
 *   cs.c         Co-Simulation: fmi2DoStep and the status functions
 *   me.c         Model Exchange
 *   derivatives.c fmi2GetDirectionalDerivative (ship_directional, ship_adjoint)
 * variables.h is generated (shipfmu.fmu.native from shipfmu/fmu/variables.py) next to this header.
 *
 *
 * - A state machine: every function checks the component pointer and the instance's state and
 *   returns fmi2Error with a logged message when called out of order.
 * - Value references, types and causalities from variables.h (generated from shipfmu/fmu/variables.py);
 *   a set of several values is checked whole before any is applied.
 * - The hardening rules of the slave (ranges at fmi2ExitInitializationMode, inputs at every step,
 *   the substep cap, capsize and non-finite states refused with the state kept), the same messages.
 * - A refused fmi2DoStep returns fmi2Discard and changes nothing. The same step with the same inputs would
 *   be refused again, so fmi2GetBooleanStatus(fmi2Terminated) is then true (fmi2LastSuccessfulTime the time
 *   the state was kept at) and a host that follows the standard ends the run there (fmpy retries a Discard
 *   for ever otherwise). The instance stays usable: a step with other inputs, a shorter step or a restored
 *   state goes on. The reason is logged once; a host that retries the same refused step REPEATS_MAX times
 *   gets fmi2Error, so that no host retries for ever.
 * - FMU states are serialized blobs (magic, version, size, GUID, FNV-1a checksum), validated on
 *   restore like any input: a foreign or corrupted blob is refused and the current state kept.
 * - Messages of status fmi2Discard and worse always reach the logger; warnings and information
 *   only with logging on (and their category enabled).
 */
#ifndef SHIP_FMI2_H
#define SHIP_FMI2_H

#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "../model/ship.h"
#include "variables.h"

#if defined(__GNUC__) && !defined(_WIN32)
#pragma GCC visibility push(hidden)
#endif

/* ------------------------------------------------------------------------------------ instance */

typedef enum {
    S_INSTANTIATED = 1 << 0, S_INIT = 1 << 1, S_STEP_COMPLETE = 1 << 2, S_EVENT = 1 << 3,
    S_CONTINUOUS = 1 << 4, S_TERMINATED = 1 << 5
} MachineState;
#define S_POST_INIT (S_STEP_COMPLETE | S_EVENT | S_CONTINUOUS | S_TERMINATED)
#define S_ANY (S_INSTANTIATED | S_INIT | S_POST_INIT)

/* the categories of the modelDescription (modeldescription.LOG_CATEGORIES): warnings and refusals */
enum { CAT_WARNING = 1, CAT_ERROR = 2, CAT_ALL = 3 };
#define MSG 2048

/* what a live instance and a live FMU state hold in their first word, and what they hold once freed */
#define TAG_INSTANCE 0x53484950494e5354ULL /* "SHIPINST" */
#define TAG_STATE 0x5348495053544154ULL    /* "SHIPSTAT" */
#define TAG_FREED 0x4652454544454144ULL    /* "FREEDEAD" */
#define REPEATS_MAX 100 /* identical refused doSteps before fmi2Error */
#define FREED_RING 64   /* the addresses of the last FMU states fmi2FreeFMUstate freed (never read) */

/* an FMU state: the serialized blob, in a list of the instance's states (what fmi2FreeFMUstate may free) */
typedef struct StateBox {
    uint64_t tag;
    struct StateBox *next;
    unsigned char blob[];
} StateBox;

typedef struct {
    uint64_t tag;
    fmi2Type type;
    char *name;
    fmi2CallbackFunctions cb;
    int host_alloc;             /* the host gave allocateMemory and freeMemory: use both, else neither */
    int logging_on, categories;
    MachineState state;
    double values[N_VARIABLES]; /* inputs and parameters (outputs are computed from the state) */
    int inputs_ok;              /* ship_inputs_ok(values) held when last asked and no value was written since: cleared
                                   by every write to values (fmi2Set*, reset, a restored state: ship_values_written) */
    double time, stop_time;     /* stop_time: HUGE_VAL when fmi2SetupExperiment gave none */
    int failed;                 /* a parameter or start value was refused at initialisation */
    char setup_error[256];      /* why the last fmi2SetupExperiment was refused ("": it was not); refuses the exit
                                   from initialisation as the pythonfmu FMU does */
    char failed_msg[1024];
    int terminated;             /* the last doStep was refused: fmi2Terminated */
    uint64_t refusal;           /* the refused step (time, size, inputs) and how often it came again */
    unsigned repeats;
    StateBox *states;
    const void *freed[FREED_RING]; /* a ring of freed states' addresses, compared, never dereferenced */
    unsigned freed_next;
    Simulator sim;
    Waves *waves[2]; /* the seaway's storage (allocated when a sea is first set up, freed with the instance): [0] the
                        instance's simulator's, [1] a scratch one's (initialisation previews, a state being restored) */
} Instance;

/* a NULL or freed instance (its tag cleared before release) cannot log: fmi2Error, nothing done */
#define BEGIN(fn, mask)                                                       \
    Instance *inst = (Instance *)c;                                           \
    if (inst == NULL || inst->tag != TAG_INSTANCE) return fmi2Error;          \
    if (!(inst->state & (mask))) return ship_bad_state(inst, fn)

#define NEED(cond, fn, what)                                                  \
    do {                                                                      \
        if (!(cond)) {                                                        \
            ship_log(inst, fmi2Error, "%s: %s", fn, what);                       \
            return fmi2Error;                                                 \
        }                                                                     \
    } while (0)


/* instance.c: logging, the state machine, memory */
void *ship_alloc(const Instance *inst, size_t n);        /* the host's allocator when it gave both, else calloc */
void ship_release(const Instance *inst, void *p);
uint64_t ship_fnv1a(const unsigned char *p, size_t n);
void ship_emit(const Instance *inst, fmi2Status status, const char *text); /* one message, '%' escaped */
void ship_log(const Instance *inst, fmi2Status status, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
fmi2Status ship_bad_state(const Instance *inst, const char *fn);
void ship_append(char *buf, size_t size, const char *text); /* "a; b" */
void ship_free_state(const Instance *inst, StateBox *box);

/* variables.c: values, their checks, outputs and derivatives */
const char *ship_type_name(int t);
void ship_reset_values(Instance *inst);
Setup ship_setup_of(const double *v);
void ship_value_errors(const double *v, int params, int inputs, char *errs, size_t size);
int ship_inputs_ok(const double *v);
int ship_inputs_ok_now(Instance *inst);     /* ship_inputs_ok(inst->values), checked once per change of the values */
void ship_values_written(Instance *inst);   /* after every write to inst->values: the inputs are checked again */
void ship_parameter_errors(const double *v, char *errs, size_t size);
void ship_input_errors(const double *v, char *errs, size_t size);
/* the simulator of values v into sim, its seaway (if any) in the instance's storage `which` (0 its own, 1 scratch):
   0, or -1 (no model, or no memory for the sea) */
int ship_make_simulator(Instance *inst, const double *v, Simulator *sim, int which);
Waves *ship_waves(Instance *inst, int which); /* the storage, allocated the first time; NULL when out of memory */
void ship_hold_inputs(Instance *inst);
int ship_rhs(Instance *inst, const char *fn, double dx[N_STATES]);

/* derivatives.c: J·seed (ship_directional) and seedᵀ·J (ship_adjoint) of the unknowns vr_unknown (der(x), outputs)
   with respect to the knowns vr_known (states in Model Exchange, Real inputs) at the current state and inputs:
   0, or -1 with the reason logged (fn: the FMI function that asks). FMI-version neutral, for an FMI 3 layer too. */
int ship_directional(Instance *inst, const char *fn, const unsigned vr_unknown[], size_t nU, const unsigned vr_known[],
                     size_t nK, const double seed[], double sens[]);
int ship_adjoint(Instance *inst, const char *fn, const unsigned vr_unknown[], size_t nU, const unsigned vr_known[],
                 size_t nK, const double seed[], double sens[]);

/* states.c */
/* the bound on |state i|; trial: of an integrator's trial state (fmi2SetContinuousStates, and an FMU state
   taken and restored in Model Exchange) */
double ship_state_bound(int i, double rudder_max, int trial);

#if defined(__GNUC__) && !defined(_WIN32)
#pragma GCC visibility pop
#endif

#endif
