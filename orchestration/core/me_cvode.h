/* CVODE for model exchange in the C loop: SUNDIALS 7's CVODE (BDF, dense Newton, root finding on the
 * event indicators) on an MeState (me_step.h), set up and called as FMPy's fmpy.sundials.CVodeSolver does.
 *
 * SUNDIALS is not compiled here nor linked: its functions are those of the SUNDIALS 7 binaries FMPy ships
 * (fmpy/sundials/<platform>/, no headers), resolved by the caller (orchestration/model_exchange.py,
 * through ctypes, from the libraries FMPy has loaded: sundials_core first) into an MeSundials table of
 * pointers with the SUNDIALS 7 prototypes declared below, which the caller has checked to be of major
 * version 7 (SUNDIALSGetVersionNumber).  Opaque SUNDIALS objects (SUNContext, N_Vector, SUNMatrix,
 * SUNLinearSolver, the CVODE memory) are void pointers here; sunrealtype is double, sunindextype
 * int64_t and SUNComm int (SUN_COMM_NULL = 0), as FMPy's binaries are built.
 *
 * The calls and their order are those of CVodeSolver (__init__, step, reset), so that the C loop and the
 * Python loop, which calls CVodeSolver, drive the same library through the same sequence: the CVODE
 * memory is made at the first CVODE step of a run (me_cvode_start, at that step's start time, from the
 * FMU's states, absolute tolerances rtol times the states' nominals, maximum step max_step, at most
 * ME_CVODE_MAX_NUM_STEPS internal steps per call), re-initialized at each event iteration and when the
 * held inputs change (me_cvode_reinit), and freed between runs (me_cvode_free).  A component without
 * continuous states integrates one dummy state x = 1 (dx = 0), as CVodeSolver does, for its root finding.
 */
#ifndef TCPA_ME_CVODE_H
#define TCPA_ME_CVODE_H

#include <stddef.h>
#include <stdint.h>

#include "me_step.h"

#define ME_CVODE_SUNDIALS_MAJOR 7
#define ME_CVODE_MAX_NUM_STEPS 100000L
#define ME_CV_BDF 2
#define ME_CV_NORMAL 1
#define ME_CV_ROOT_RETURN 2

typedef int (*MeCvRhsFn)(double t, void *y, void *ydot, void *user_data);
typedef int (*MeCvRootFn)(double t, void *y, double *gout, void *user_data);

/* The SUNDIALS 7 functions called, with their prototypes (sundials_*.h, cvode.h, cvode_ls.h of 7.x). */
typedef struct {
    int (*SUNContext_Create)(int comm, void **sunctx);
    int (*SUNContext_Free)(void **sunctx);
    void *(*N_VNew_Serial)(int64_t length, void *sunctx);
    void (*N_VDestroy)(void *v);
    double *(*N_VGetArrayPointer)(void *v);
    void *(*SUNDenseMatrix)(int64_t m, int64_t n, void *sunctx);
    void (*SUNMatDestroy)(void *matrix);
    void *(*SUNLinSol_Dense)(void *y, void *matrix, void *sunctx);
    int (*SUNLinSolFree)(void *solver);
    void *(*CVodeCreate)(int lmm, void *sunctx);
    int (*CVodeInit)(void *cvode_mem, MeCvRhsFn f, double t0, void *y0);
    int (*CVodeSVtolerances)(void *cvode_mem, double reltol, void *abstol);
    int (*CVodeRootInit)(void *cvode_mem, int nrtfn, MeCvRootFn g);
    int (*CVodeSetLinearSolver)(void *cvode_mem, void *solver, void *matrix);
    int (*CVodeSetMaxStep)(void *cvode_mem, double hmax);
    int (*CVodeSetMaxNumSteps)(void *cvode_mem, long mxsteps);
    int (*CVodeSetNoInactiveRootWarn)(void *cvode_mem);
    int (*CVodeSetUserData)(void *cvode_mem, void *user_data);
    int (*CVode)(void *cvode_mem, double tout, void *yout, double *tret, int itask);
    int (*CVodeGetRootInfo)(void *cvode_mem, int *rootsfound);
    int (*CVodeReInit)(void *cvode_mem, double t0, void *y0);
    void (*CVodeFree)(void **cvode_mem);
} MeSundials;

/* The CVODE of one ME component (MeState.cvode). */
typedef struct MeCvode {
    const MeSundials *sun;
    int (*get_nominals)(void *, double[], size_t); /* fmi2/fmi3GetNominalsOfContinuousStates */
    void *nominals_instance;        /* the FMU instance get_nominals takes */
    double rtol;                    /* relative tolerance */
    double max_step;                /* [s] CVODE's largest step */
    size_t n_inputs;                /* the FMU's Real inputs: a change of their values re-initializes CVODE */
    const unsigned int *input_vr;   /* n_inputs */
    double *inputs;                 /* 2 n_inputs: their values now, then at the last CVODE step's start */
    int *roots;                     /* nz (at least 1): CVodeGetRootInfo's answer */
    int have_inputs;                /* inputs[n_inputs..] holds the values at the last step's start */
    int flag;                       /* the last failing CVODE return (< 0), 0 if none; for the log */
    double flag_time;               /* [s] the time of the step it failed in */
    void *context, *mem, *y, *abstol, *matrix, *solver;  /* SUNDIALS' objects; NULL until me_cvode_start */
} MeCvode;

/* CVODE made at t from the FMU's states (CVodeSolver.__init__). */
int me_cvode_start(MeState *m, double t);
/* CVODE re-initialized at t from the FMU's states (CVodeSolver.reset). */
int me_cvode_reinit(MeState *m, double t);
/* CVODE to t_next (CVode, CV_NORMAL; CVodeSolver.step), the FMU's states set to its answer at *t_ret;
 * *root: a root of an event indicator was found at *t_ret. */
int me_cvode_advance(MeState *m, double t_next, int *root, double *t_ret);
/* Whether the FMU's inputs differ from those at the last step's start (bit for bit); they are kept. */
int me_cvode_inputs_changed(MeState *m, int *changed);
/* SUNDIALS' objects of the component freed: the next CVODE step makes them anew (a new run). */
COSIM_API void me_cvode_free(void *me);

#endif
