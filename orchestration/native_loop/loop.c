/* The hot loop of orchestration.master._LoopPlan.run in C.
 *
 * One call runs the communication points k = k_begin .. k_end - 1 of an
 * event-free segment with the same Gauss-Seidel semantics as the Python loop:
 *
 *   1. fmi2GetReal of the state-only outputs of every component that has any;
 *   2. per component in signal-flow order: copy its inputs from the value
 *      buffers, fmi2SetReal, then fmi2GetReal of its feedthrough outputs;
 *   3. copy the recorded values into row k of the result buffer;
 *   4. unless k == n_steps: fmi2DoStep(t_k, h) on every component in order,
 *
 * with t_k = k * h computed from k.  Values move only by copying doubles, so
 * the rows are bit-identical to the Python loop's.  A call returning a status
 * above fmi2Warning stops the loop: the component, the call, k and the status
 * are written to *failure and the function returns 1 (0 when the segment ran).
 *
 * The FMU functions are reached through their pointers; nothing here links
 * against an FMU or depends on the FMI headers beyond the fmi2 signatures.
 */

#include <stddef.h>

#if defined(_WIN32)
#define TCPA_LOOP_EXPORT __declspec(dllexport)
#else
#define TCPA_LOOP_EXPORT __attribute__((visibility("default")))
#endif

typedef int (*tcpa_get_real)(void *c, const unsigned int *vr, size_t nvr, double *value);
typedef int (*tcpa_set_real)(void *c, const unsigned int *vr, size_t nvr, const double *value);
typedef int (*tcpa_do_step)(void *c, double t, double h, int no_set_prior_state);

typedef struct {
    tcpa_get_real get_real;
    tcpa_set_real set_real;
    tcpa_do_step do_step;
    void *component;
    size_t n_state;                 /* outputs that depend on the state only */
    const unsigned int *state_vr;
    double *state_val;
    size_t n_ft;                    /* outputs with direct feedthrough */
    const unsigned int *ft_vr;
    double *ft_val;
    size_t n_in;                    /* inputs, each copied from *in_src[i] */
    const unsigned int *in_vr;
    double *in_val;
    const double *const *in_src;
} tcpa_loop_component;

enum { TCPA_CALL_GET_REAL = 0, TCPA_CALL_SET_REAL = 1, TCPA_CALL_DO_STEP = 2 };

typedef struct {
    int component;                  /* index into the components array */
    int call;                       /* TCPA_CALL_* */
    long long k;                    /* communication point of the failing call */
    int status;                     /* the fmi2Status returned */
} tcpa_loop_failure;

#define FAIL(index, what, status_value)      \
    do {                                     \
        failure->component = (int)(index);   \
        failure->call = (what);              \
        failure->k = k;                      \
        failure->status = (status_value);    \
        return 1;                            \
    } while (0)

TCPA_LOOP_EXPORT int tcpa_loop_run(const tcpa_loop_component *comps, int n_comps, long long k_begin,
                                   long long k_end, long long n_steps, double h, const double *const *record,
                                   size_t width, double *rows, tcpa_loop_failure *failure)
{
    long long k;
    for (k = k_begin; k < k_end; k++) {
        const double t = (double)k * h;
        double *row = rows + (size_t)k * width;
        int i, status;
        size_t j;
        for (i = 0; i < n_comps; i++) {
            const tcpa_loop_component *e = &comps[i];
            if (e->n_state) {
                status = e->get_real(e->component, e->state_vr, e->n_state, e->state_val);
                if (status > 1) FAIL(i, TCPA_CALL_GET_REAL, status);
            }
        }
        for (i = 0; i < n_comps; i++) {
            const tcpa_loop_component *e = &comps[i];
            if (e->n_in) {
                for (j = 0; j < e->n_in; j++) e->in_val[j] = *e->in_src[j];
                status = e->set_real(e->component, e->in_vr, e->n_in, e->in_val);
                if (status > 1) FAIL(i, TCPA_CALL_SET_REAL, status);
            }
            if (e->n_ft) {
                status = e->get_real(e->component, e->ft_vr, e->n_ft, e->ft_val);
                if (status > 1) FAIL(i, TCPA_CALL_GET_REAL, status);
            }
        }
        for (j = 0; j < width; j++) row[j] = *record[j];
        if (k == n_steps) break;
        for (i = 0; i < n_comps; i++) {
            status = comps[i].do_step(comps[i].component, t, h, 1);
            if (status > 1) FAIL(i, TCPA_CALL_DO_STEP, status);
        }
    }
    return 0;
}
