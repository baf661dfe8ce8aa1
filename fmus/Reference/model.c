/* Reference: r(t) of tcpa_fmi/signals.py (step, pulse, sine, composite, multistep), a pure
 * function of time held at offset before start_time; not a sampled block: any communication step.
 * CS: r at the communication point t + h rounded to 1 ns (so that k h lands on the switching instants
 * the signal is defined on), starting from the start time of fmi2SetupExperiment.
 * ME: no states; r from the time, with the segment of a piecewise-constant signal (before the
 * start, each pulse edge, each multistep level) held between time events at its switching
 * instants, so r is continuous in continuous-time mode and jumps at events only. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "runtime.h"

#define MAX_LEVELS (TCPA_STRING_SIZE / 2)

enum { KIND_STEP, KIND_PULSE, KIND_SINE, KIND_COMPOSITE, KIND_MULTISTEP };
static const char *const KINDS[] = {"step", "pulse", "sine", "composite", "multistep"};

typedef struct {
    int kind;
    int n_levels;
    double levels[MAX_LEVELS];
    double t;       /* CS: time of the current communication point [s], rounded to 1 ns */
    double seg;     /* ME: segment held since the last event (-1 before the start) */
    double seg_next; /* ME: segment of the next time event */
    double t_next;  /* ME: time of the next event [s], INFINITY if none */
} ModelData;

const size_t MODEL_STATE_SIZE = sizeof(ModelData);

static const double PI = 3.141592653589793;

/* The levels of a multistep: decimal numbers separated by spaces or commas (tcpa_fmi.signals.parse_levels).
 * Returns their count, or -1 if a token is not a decimal number (strtod's hex floats included) or there are
 * more than capacity. */
static int parse_levels(const char *text, double *levels, int capacity) {
    const char *separators = " \t\n\r\f\v,";
    int count = 0;
    for (;;) {
        char *end;
        text += strspn(text, separators);
        if (!*text) return count;
        if (count == capacity) return -1;
        levels[count] = strtod(text, &end);
        if (end == text || (*end && !strchr(separators, *end))) return -1;
        for (; text < end; text++)
            if (*text == 'x' || *text == 'X') return -1;
        count++;
        text = end;
    }
}

/* ---- the signal ---------------------------------------------------------------------- */

static double schedule(Instance *inst, int scheduled);

/* tcpa_fmi.signals.ReferenceParams.problems */
int model_configure(Instance *inst) {
    const Variables *v = VARS(inst);
    ModelData *s = DATA(inst);
    const char *const names[10] = {"offset", "amplitude", "start_time", "period", "duty",
                             "frequency", "phase", "amplitude2", "frequency2", "hold"};
    const double values[10] = {v->offset, v->amplitude, v->start_time, v->period, v->duty,
                               v->frequency, v->phase, v->amplitude2, v->frequency2, v->hold};
    double levels[MAX_LEVELS];
    int i, kind = -1, n_levels = 0, found = 0;
    for (i = 0; i < 5; i++)
        if (strcmp(v->kind, KINDS[i]) == 0) kind = i;
    if (kind < 0) {
        tcpa_invalid_parameter(inst, "kind = '%s' must be one of step, pulse, sine, composite, multistep", v->kind);
        found++;
    }
    found += tcpa_not_finite_problems(inst, names, values, 10);
    if (found) return found;
    if (kind == KIND_PULSE) {
        if (v->period <= 0.0) {
            tcpa_invalid_parameter(inst, "period = %s must be > 0", TCPA_NUMBER(v->period));
            found++;
        }
        if (!(0.0 < v->duty && v->duty < 1.0)) {
            tcpa_invalid_parameter(inst, "duty = %s must be in (0, 1)", TCPA_NUMBER(v->duty));
            found++;
        }
    }
    if ((kind == KIND_SINE || kind == KIND_COMPOSITE) && (v->frequency < 0.0 || v->frequency2 < 0.0)) {
        tcpa_invalid_parameter(inst, "frequency = %s, frequency2 = %s must be >= 0", TCPA_NUMBER(v->frequency),
                               TCPA_NUMBER(v->frequency2));
        found++;
    }
    if (kind == KIND_MULTISTEP) {
        if (v->hold <= 0.0) {
            tcpa_invalid_parameter(inst, "hold = %s must be > 0", TCPA_NUMBER(v->hold));
            found++;
        }
        n_levels = parse_levels(v->levels, levels, MAX_LEVELS);
        if (n_levels < 0) {
            tcpa_invalid_parameter(inst, "levels = '%s' must be numbers separated by spaces", v->levels);
            found++;
        } else {
            int finite = n_levels > 0;
            for (i = 0; i < n_levels; i++)
                if (!isfinite(levels[i])) finite = 0;
            if (!finite) {
                tcpa_invalid_parameter(inst, "levels = '%s' must hold at least one finite number", v->levels);
                found++;
            }
        }
    }
    if (found) return found;
    s->kind = kind;
    s->n_levels = n_levels;
    memcpy(s->levels, levels, sizeof(double) * (size_t)n_levels);
    /* ME, a tunable timing parameter changed: the segment and the next switching instant of the new signal */
    if (inst->is_me && (inst->mode == MODE_EVENT || inst->mode == MODE_CONTINUOUS))
        inst->core.next_event = schedule(inst, 0);
    return 0;
}

/* tcpa_fmi.signals.reference_value */
static double reference_value(const Variables *v, const ModelData *s, double t) {
    double tau = t - v->start_time;
    if (tau < 0.0) return v->offset;
    switch (s->kind) {
    case KIND_STEP:
        return v->offset + v->amplitude;
    case KIND_PULSE:
        return v->offset + (fmod(tau, v->period) < v->duty * v->period ? v->amplitude : 0.0);
    case KIND_SINE:
        return v->offset + v->amplitude * sin(2.0 * PI * v->frequency * tau + v->phase);
    case KIND_COMPOSITE:
        return v->offset + v->amplitude * sin(2.0 * PI * v->frequency * tau + v->phase) +
               v->amplitude2 * sin(2.0 * PI * v->frequency2 * tau);
    default: {
        double index = floor(tau / v->hold);
        return s->levels[index < (double)(s->n_levels - 1) ? (int)index : s->n_levels - 1];
    }
    }
}

/* The segment reference_value is in at time t: -1 before the start; pulse 2 n (high) or
 * 2 n + 1 (low) in period n; multistep the level index; 0 otherwise.  Non-decreasing in t. */
static double segment_at(const Variables *v, const ModelData *s, double t) {
    double tau = t - v->start_time;
    if (tau < 0.0) return -1.0;
    if (s->kind == KIND_PULSE) {
        double phase = fmod(tau, v->period), n = nearbyint((tau - phase) / v->period);
        return 2.0 * n + (phase < v->duty * v->period ? 0.0 : 1.0);
    }
    if (s->kind == KIND_MULTISTEP) {
        double index = floor(tau / v->hold);
        return index < (double)(s->n_levels - 1) ? index : (double)(s->n_levels - 1);
    }
    return 0.0;
}

/* The segment after seg, or -2 if the signal has no further switching instant */
static double following_segment(const Variables *v, const ModelData *s, double seg) {
    (void)v;
    if (seg < 0.0) return 0.0;
    if (s->kind == KIND_PULSE) return seg + 1.0;
    if (s->kind == KIND_MULTISTEP && seg < (double)(s->n_levels - 1)) return seg + 1.0;
    return -2.0;
}

/* The first time after `after` at which segment_at reaches seg: the switching instant computed
 * from the parameters, moved by a few ulps if rounding puts the switch next to it. */
static double switching_time(const Variables *v, const ModelData *s, double seg, double after) {
    double tau, t, before;
    int i;
    if (seg == 0.0) {
        tau = 0.0;
    } else if (s->kind == KIND_PULSE) {
        double n = floor(seg / 2.0);
        tau = n * v->period + (fmod(seg, 2.0) != 0.0 ? v->duty * v->period : 0.0);
    } else {
        tau = seg * v->hold;
    }
    t = v->start_time + tau;
    for (i = 0; i < 64 && segment_at(v, s, t) < seg; i++) t = nextafter(t, INFINITY);
    for (i = 0; i < 64; i++) {
        before = nextafter(t, -INFINITY);
        if (!(before > after) || segment_at(v, s, before) < seg) break;
        t = before;
    }
    return t > after ? t : nextafter(after, INFINITY);
}

/* ME: hold the segment of time t (or the scheduled one, if the importer reached its instant up
 * to rounding) and schedule the next switching instant. */
static double schedule(Instance *inst, int scheduled) {
    const Variables *v = VARS(inst);
    ModelData *s = DATA(inst);
    double t = inst->core.time, seg = segment_at(v, s, t), next;
    if (scheduled && s->seg_next > seg) seg = s->seg_next;
    s->seg = seg;
    next = following_segment(v, s, seg);
    s->seg_next = next;
    s->t_next = next < -1.0 ? INFINITY : switching_time(v, s, next, t);
    return s->t_next;
}

void model_restart(Instance *inst) {
    ModelData *s = DATA(inst);
    s->t = inst->core.time;
    schedule(inst, 0);
}

void model_outputs(Instance *inst) { VARS(inst)->r = reference_value(VARS(inst), DATA(inst), DATA(inst)->t); }

int model_advance(Instance *inst, double t, double h) {
    DATA(inst)->t = nearbyint((t + h) * 1e9) / 1e9;
    return 0;
}

TCPA_NO_CONTINUOUS_STATES

/* A function of time, not a sampled block: any communication step. */
TCPA_ANY_STEP

double model_event(Instance *inst) {
    const ModelData *s = DATA(inst);
    return schedule(inst, isfinite(s->t_next) && tcpa_time_reached(inst->core.time, s->t_next));
}

/* r from the time in the held segment: the formula where it is continuous, the held level where
 * it is piecewise constant */
void model_me_outputs(Instance *inst) {
    const Variables *v = VARS(inst);
    const ModelData *s = DATA(inst);
    double t = inst->core.time, r;
    if (s->seg < 0.0) {
        r = v->offset;
    } else if (s->kind == KIND_PULSE) {
        r = v->offset + (fmod(s->seg, 2.0) == 0.0 ? v->amplitude : 0.0);
    } else if (s->kind == KIND_MULTISTEP) {
        r = s->levels[(int)s->seg];
    } else if (s->kind == KIND_STEP) {
        r = v->offset + v->amplitude;
    } else {
        double tau = t - v->start_time, phase = 2.0 * PI * v->frequency * tau + v->phase;
        r = v->offset + v->amplitude * sin(phase);
        if (s->kind == KIND_COMPOSITE) r = r + v->amplitude2 * sin(2.0 * PI * v->frequency2 * tau);
    }
    VARS(inst)->r = r;
}
