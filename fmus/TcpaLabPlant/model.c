/* TcpaLabPlant: the virtual bench of tcpa_fmi/models/lab_plant.py (thermal + mechanical TCPA, coil contact,
 * seeded sensor noise).
 *
 * CS: classical RK4 with the inputs held, substeps(h) sub-steps per step, the coil-contact clamp after each
 * sub-step (lab_update); the sensor noise is sampled at t0 + k Ts (sample 0 at the restart), in CS the samples
 * due in (t, t + h].
 * ME: states dT, y, y_dot of the same equations; the coil contact is a mode: free, event indicator
 * y_max - y; at y >= y_max the state is clamped (y = y_max, a contracting y_dot = 0) and, if the net force
 * still contracts, the coil is solid (y' = y'' = 0) until the contact acceleration, its event indicator
 * then, falls below 0; the noise samples are time events. */
#include <math.h>
#include <string.h>

#include "controllers.h"
#include "runtime.h"

typedef struct {
    TcpaNoise rng;
    double dT;          /* temperature rise over ambient [K] */
    double y;           /* true displacement [%] */
    double w;           /* displacement rate [%/s] */
    double noise;       /* sensor noise of this sample [%] */
    double rate;        /* max(mechanical_rate, thermal_rate_bound) of the parameters configured [1/s] */
    int contact;        /* ME: the coil is solid (y = y_max, y' = 0) */
} ModelData;

const size_t MODEL_STATE_SIZE = sizeof(ModelData);

#define RK4_RATE_STEP 0.25  /* largest h |lambda| of the fastest mode per RK4 sub-step */
#define MAX_SUBSTEPS 10000  /* lab_plant.MAX_SUBSTEPS: most RK4 sub-steps per 1 ms step */
#define CAP_STEP 0.001      /* the step [s] MAX_SUBSTEPS refers to */
#define DT_RANGE 250.0      /* lab_plant.DT_RANGE [K]: the operating range of the thermal rate bound */
#define U_RANGE 400.0       /* lab_plant.U_RANGE [V^2] */
#define WIND_RANGE 20.0     /* lab_plant.WIND_RANGE [m/s] */

/* lab_plant.mechanical_rate: d/m + sqrt(k/m) [1/s] */
static double mechanical_rate(const Variables *v) { return v->d / v->m + sqrt(v->k / v->m); }

/* lab_plant.thermal_rate_bound: |d(dT')/d(dT)| [1/s] bounded over the operating range */
static double thermal_rate_bound(const Variables *v) {
    double convection = v->Sc * ((v->h0 + v->h_wind * sqrt(WIND_RANGE)) + 1.25 * v->h_nat * sqrt(sqrt(DT_RANGE)));
    double r_min = 1.0 + v->alpha_R * DT_RANGE, joule;
    if (!(r_min < 1.0)) r_min = 1.0;  /* min(1.0, r_min) */
    joule = U_RANGE * fabs(v->alpha_R) / ((v->R0 * r_min) * r_min);
    return (convection + joule) / v->Cv;
}

/* max(mechanical_rate, thermal_rate_bound) [1/s]: what substeps needs of the parameters */
static double fastest_rate(const Variables *v) {
    double mech = mechanical_rate(v), thermal = thermal_rate_bound(v);
    return thermal > mech ? thermal : mech;  /* max(mech, thermal) */
}

/* LabPlantParams._rate_problems: rates needing more than MAX_SUBSTEPS RK4 sub-steps per 1 ms step */
static int rate_problems(Instance *inst) {
    const Variables *v = VARS(inst);
    int found = 0;
    double rate = mechanical_rate(v);
    if (!(CAP_STEP * rate / RK4_RATE_STEP <= MAX_SUBSTEPS)) {
        tcpa_invalid_parameter(inst, "d = %s, k = %s, m = %s: the mechanical rate d/m + sqrt(k/m) = %s 1/s "
                               "needs more than %d RK4 sub-steps per 1 ms step", TCPA_NUMBER(v->d),
                               TCPA_NUMBER(v->k), TCPA_NUMBER(v->m), TCPA_NUMBER(rate), MAX_SUBSTEPS);
        found++;
    }
    rate = thermal_rate_bound(v);
    if (!(CAP_STEP * rate / RK4_RATE_STEP <= MAX_SUBSTEPS)) {
        tcpa_invalid_parameter(inst, "Sc = %s, h0 = %s, h_nat = %s, h_wind = %s, alpha_R = %s, R0 = %s, Cv = %s: "
                               "the thermal rate reaches %s 1/s (dT <= %s K, v^2 <= %s V^2, wind <= %s m/s) "
                               "and needs more than %d RK4 sub-steps per 1 ms step",
                               TCPA_NUMBER(v->Sc), TCPA_NUMBER(v->h0), TCPA_NUMBER(v->h_nat), TCPA_NUMBER(v->h_wind),
                               TCPA_NUMBER(v->alpha_R), TCPA_NUMBER(v->R0), TCPA_NUMBER(v->Cv), TCPA_NUMBER(rate),
                               TCPA_NUMBER(DT_RANGE), TCPA_NUMBER(U_RANGE), TCPA_NUMBER(WIND_RANGE), MAX_SUBSTEPS);
        found++;
    }
    return found;
}

int model_configure(Instance *inst) {
    const Variables *v = VARS(inst);
    /* LabPlantParams._POSITIVE + _NON_NEGATIVE + ("alpha_R", "T_amb") */
    const char *const names[14] = {"Cv", "R0", "Sc", "m", "k", "c", "y_max", "h0", "h_nat", "h_wind", "d", "sigma",
                             "alpha_R", "T_amb"};
    const double values[14] = {v->Cv, v->R0, v->Sc, v->m, v->k, v->c, v->y_max, v->h0, v->h_nat, v->h_wind,
                               v->d, v->sigma, v->alpha_R, v->T_amb};
    const int sample = tcpa_sample_period_problems(inst, v->Ts);
    int i, problems = 0, not_finite = 0;
    not_finite += tcpa_not_finite_problems(inst, names, values, 14);
    if (not_finite) return sample + not_finite;
    for (i = 0; i < 7; i++) {
        if (values[i] <= 0) {
            tcpa_invalid_parameter(inst, "%s = %s must be > 0", names[i], TCPA_NUMBER(values[i]));
            problems++;
        }
    }
    for (i = 7; i < 12; i++) {
        if (values[i] < 0) {
            tcpa_invalid_parameter(inst, "%s = %s must be >= 0", names[i], TCPA_NUMBER(values[i]));
            problems++;
        }
    }
    if (fabs(v->alpha_R) > 0.002) {
        tcpa_invalid_parameter(inst, "alpha_R = %s must be within +/-0.002 1/K (a few %% over ~100 K)",
                               TCPA_NUMBER(v->alpha_R));
        problems++;
    }
    if (v->h0 == 0 && v->h_nat == 0) {
        tcpa_invalid_parameter(inst, "h0 = 0 and h_nat = 0: no cooling in standing air, "
                                     "the temperature would not settle");
        problems++;
    }
    if (v->seed < 0) {
        tcpa_invalid_parameter(inst, "seed = %d must be >= 0", v->seed);
        problems++;
    }
    if (!problems) problems = rate_problems(inst);
    if (!problems && !sample) DATA(inst)->rate = fastest_rate(v);  /* the parameters change only through here */
    return sample + problems;
}

/* lab_plant.substeps: RK4 sub-steps per step dt [s] keeping h |lambda| <= 0.25 for the mechanical and
 * thermal rates, the larger given as rate [1/s] (fastest_rate). */
static long long substeps(double rate, double dt) {
    double n = ceil(dt * rate / RK4_RATE_STEP);
    return n > 1.0 ? (long long)n : 1;
}

void model_restart(Instance *inst) {
    ModelData *s = DATA(inst);
    const Variables *v = VARS(inst);
    tcpa_noise_seed(&s->rng, v->seed);
    s->dT = 0.0;
    s->y = 0.0;
    s->w = 0.0;
    s->noise = tcpa_noise_gauss(&s->rng, v->sigma);  /* initial_state draws the first sample */
    s->contact = 0;
}

void model_outputs(Instance *inst) {
    Variables *v = VARS(inst);
    const ModelData *s = DATA(inst);
    v->y = s->y + s->noise;
    v->y_true = s->y;
    v->T = v->T_amb + s->dT;
    v->dT = s->dT;
    v->y_dot = s->w;
}

/* The noise samples due at t. */
static void sample_noise(Instance *inst, double t) {
    while (tcpa_clock_take_due(&inst->core.samples, VARS(inst)->Ts, t))
        DATA(inst)->noise = tcpa_noise_gauss(&DATA(inst)->rng, VARS(inst)->sigma);
}

/* The right-hand sides of lab_update with the inputs held (same operation order). */
typedef struct {
    double u, Cv, R0, aR, Sc, hw, hn, inv_m, d, k, force, c1000;
} Rates;

static Rates rates(const Variables *v) {
    Rates r;
    r.u = v->v * v->v;
    r.Cv = v->Cv;
    r.R0 = v->R0;
    r.aR = v->alpha_R;
    r.Sc = v->Sc;
    r.hw = v->h0 + v->h_wind * sqrt(fabs(v->wind));
    r.hn = v->h_nat;
    r.inv_m = 1.0 / v->m;
    r.d = v->d;
    r.k = v->k;
    r.force = 1000.0 * v->load;
    r.c1000 = 1000.0 * v->c;
    return r;
}

static double f_T(const Rates *r, double T) {
    return (r->u / (r->R0 * (1.0 + r->aR * T)) - (r->hw + r->hn * sqrt(sqrt(fabs(T)))) * r->Sc * T) / r->Cv;
}

static double f_w(const Rates *r, double T, double y, double w) {
    return (r->c1000 * T - r->force - r->d * w - r->k * y) * r->inv_m;
}

int model_advance(Instance *inst, double t, double dt) {
    ModelData *s = DATA(inst);
    const Variables *v = VARS(inst);
    const Rates r = rates(v);
    const long long n = substeps(s->rate, dt);
    const double h = dt / (double)n, half = 0.5 * h, y_max = v->y_max;
    double T = s->dT, y = s->y, w = s->w;
    long long i;
    (void)t;
    for (i = 0; i < n; i++) {
        double kT1, ky1, kw1, T2, y2, w2, kT2, ky2, kw2, T3, y3, w3, kT3, ky3, kw3, T4, y4, w4, kT4, ky4, kw4;
        double sixth;
        kT1 = f_T(&r, T);
        ky1 = w;
        kw1 = f_w(&r, T, y, w);
        T2 = T + half * kT1;
        y2 = y + half * ky1;
        w2 = w + half * kw1;
        kT2 = f_T(&r, T2);
        ky2 = w2;
        kw2 = f_w(&r, T2, y2, w2);
        T3 = T + half * kT2;
        y3 = y + half * ky2;
        w3 = w + half * kw2;
        kT3 = f_T(&r, T3);
        ky3 = w3;
        kw3 = f_w(&r, T3, y3, w3);
        T4 = T + h * kT3;
        y4 = y + h * ky3;
        w4 = w + h * kw3;
        kT4 = f_T(&r, T4);
        ky4 = w4;
        kw4 = f_w(&r, T4, y4, w4);
        sixth = h / 6.0;
        T += sixth * (kT1 + 2.0 * (kT2 + kT3) + kT4);
        y += sixth * (ky1 + 2.0 * (ky2 + ky3) + ky4);
        w += sixth * (kw1 + 2.0 * (kw2 + kw3) + kw4);
        if (y >= y_max) {
            y = y_max;
            if (w > 0.0) w = 0.0;
        }
    }
    s->dT = T;
    s->y = y;
    s->w = w;
    sample_noise(inst, t + dt);
    return 0;
}

/* ---- model exchange ----------------------------------------------------------------- */

void model_get_states(Instance *inst, double *x) {
    const ModelData *s = DATA(inst);
    x[0] = s->dT;
    x[1] = s->y;
    x[2] = s->w;
}

void model_set_states(Instance *inst, const double *x) {
    ModelData *s = DATA(inst);
    s->dT = x[0];
    s->y = x[1];
    s->w = x[2];
}

/* Acceleration [%/s^2] of the coil held at y_max at rest: > 0 presses it solid, < 0 pulls it free. */
static double contact_acceleration(Instance *inst) {
    const Rates r = rates(VARS(inst));
    return f_w(&r, DATA(inst)->dT, VARS(inst)->y_max, 0.0);
}

void model_derivatives(Instance *inst, double *dx) {
    const Variables *v = VARS(inst);
    const ModelData *s = DATA(inst);
    const Rates r = rates(v);
    dx[0] = f_T(&r, s->dT);
    if (s->contact) {
        dx[1] = 0.0;
        dx[2] = 0.0;
    } else {
        dx[1] = s->w;
        dx[2] = f_w(&r, s->dT, s->y, s->w);
    }
}

void model_event_indicators(Instance *inst, double *z) {
    const ModelData *s = DATA(inst);
    z[0] = s->contact ? contact_acceleration(inst) : VARS(inst)->y_max - s->y;
}

double model_event(Instance *inst) {
    ModelData *s = DATA(inst);
    const Variables *v = VARS(inst);
    /* every event of the event iteration comes here (state events too): the samples due */
    sample_noise(inst, inst->core.time);
    if (s->contact) {
        if (contact_acceleration(inst) < 0.0) s->contact = 0;  /* released: starts free at y_max, at rest */
    } else if (s->y >= v->y_max) {
        s->y = v->y_max;                                       /* the CS clamp */
        if (s->w > 0.0) s->w = 0.0;
        if (s->w == 0.0 && contact_acceleration(inst) > 0.0) s->contact = 1;
    }
    return tcpa_clock_next(&inst->core.samples, v->Ts);
}

void model_me_outputs(Instance *inst) { model_outputs(inst); }

/* A continuous plant: any h in CS; its sensor's samples are time events in ME. */
TCPA_ANY_STEP
