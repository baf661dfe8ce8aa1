/* Reference: r(t) of tcpa_fmi/signals.py (step, pulse, sine, composite, multistep), a pure
 * function of time held at offset before start_time.
 * CS: as the Python slave, r at the communication point t rounded to 1 ns (Python's round(t, 9)),
 * starting from the start time of fmi2SetupExperiment.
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
} ModelState;

const size_t MODEL_STATE_SIZE = sizeof(ModelState);

#define S(inst) ((ModelState *)(inst)->model)

static const double PI = 3.141592653589793;

/* ---- Python's str(), float() and repr() of the String parameters --------------------- */

/* Length of the whitespace character at s (str.split's whitespace, ASCII and the common
 * Unicode spaces in UTF-8), 0 if s is not whitespace. */
static int space_length(const unsigned char *s) {
    if (*s == ' ' || (*s >= 0x09 && *s <= 0x0d) || (*s >= 0x1c && *s <= 0x1f)) return 1;
    if (s[0] == 0xc2 && (s[1] == 0x85 || s[1] == 0xa0)) return 2;
    if (s[0] == 0xe1 && s[1] == 0x9a && s[2] == 0x80) return 3;                  /* U+1680 */
    if (s[0] == 0xe2 && s[1] == 0x80 && ((s[2] >= 0x80 && s[2] <= 0x8a) || s[2] == 0xa8 || s[2] == 0xa9 ||
                                         s[2] == 0xaf))
        return 3;                                                                  /* U+2000-200A, 2028, 2029, 202F */
    if (s[0] == 0xe2 && s[1] == 0x81 && s[2] == 0x9f) return 3;                  /* U+205F */
    if (s[0] == 0xe3 && s[1] == 0x80 && s[2] == 0x80) return 3;                  /* U+3000 */
    return 0;
}

static int separator_length(const unsigned char *s) { return *s == ',' ? 1 : space_length(s); }

/* Python's float() of one token (ASCII digits; underscores between digits; inf, infinity, nan).
 * Returns 0 and the value, or -1 if Python would raise ValueError.  The digits are converted
 * by strtod without a decimal point, so the host's locale does not matter. */
static int parse_float(const char *token, size_t len, double *value) {
    char digits[TCPA_STRING_SIZE + 32];
    size_t i = 0, n = 0;
    long exponent = 0, e_value = 0;
    int negative = 0, any = 0, e_negative = 0;
    const char *words[3] = {"inf", "infinity", "nan"};
    int w;
    if (i < len && (token[i] == '+' || token[i] == '-')) negative = token[i++] == '-';
    for (w = 0; w < 3; w++) {
        size_t k, wl = strlen(words[w]);
        if (len - i != wl) continue;
        for (k = 0; k < wl; k++)
            if ((token[i + k] | 0x20) != words[w][k]) break;
        if (k == wl) {
            *value = w < 2 ? (negative ? -INFINITY : INFINITY) : NAN;
            return 0;
        }
    }
    /* digitpart ["." [digitpart]] | "." digitpart, then [e [sign] digitpart]; "_" only between digits */
    while (i < len && token[i] >= '0' && token[i] <= '9') {
        if (n || token[i] != '0') digits[n++] = token[i];
        any = 1;
        i++;
        if (i + 1 < len && token[i] == '_' && token[i + 1] >= '0' && token[i + 1] <= '9') i++;
    }
    if (i < len && token[i] == '.') {
        i++;
        while (i < len && token[i] >= '0' && token[i] <= '9') {
            if (n || token[i] != '0') digits[n++] = token[i];
            exponent--;
            any = 1;
            i++;
            if (i + 1 < len && token[i] == '_' && token[i + 1] >= '0' && token[i + 1] <= '9') i++;
        }
    }
    if (!any) return -1;
    if (i < len && (token[i] == 'e' || token[i] == 'E')) {
        int e_any = 0;
        i++;
        if (i < len && (token[i] == '+' || token[i] == '-')) e_negative = token[i++] == '-';
        while (i < len && token[i] >= '0' && token[i] <= '9') {
            if (e_value < 100000) e_value = 10 * e_value + (token[i] - '0');
            e_any = 1;
            i++;
            if (i + 1 < len && token[i] == '_' && token[i + 1] >= '0' && token[i + 1] <= '9') i++;
        }
        if (!e_any) return -1;
    }
    if (i != len) return -1;
    exponent += e_negative ? -e_value : e_value;
    if (n == 0) {
        *value = negative ? -0.0 : 0.0;
        return 0;
    }
    snprintf(digits + n, sizeof(digits) - n, "e%ld", exponent);
    *value = strtod(digits, NULL);
    if (negative) *value = -*value;
    return 0;
}

/* tcpa_fmi.signals.parse_levels: -1 if a token is not a number (ValueError), else the count */
static int parse_levels(const char *text, double *levels, int capacity) {
    const unsigned char *s = (const unsigned char *)text;
    int count = 0;
    for (;;) {
        const unsigned char *start;
        int skip;
        while ((skip = separator_length(s)) > 0) s += skip;
        if (!*s) return count;
        start = s;
        while (*s && separator_length(s) == 0) s++;
        if (count == capacity) return -1;
        if (parse_float((const char *)start, (size_t)(s - start), &levels[count]) != 0) return -1;
        count++;
    }
}

/* Python's repr() of a str: quotes, backslash escapes of the quote, \\ and control characters */
static const char *str_repr(char *buf, size_t size, const char *text) {
    const unsigned char *s = (const unsigned char *)text;
    char quote = (strchr(text, '\'') && !strchr(text, '"')) ? '"' : '\'';
    size_t n = 0;
    buf[n++] = quote;
    for (; *s && n + 8 < size; s++) {
        if (*s == (unsigned char)quote || *s == '\\') {
            buf[n++] = '\\';
            buf[n++] = (char)*s;
        } else if (*s == '\t' || *s == '\n' || *s == '\r') {
            buf[n++] = '\\';
            buf[n++] = *s == '\t' ? 't' : (*s == '\n' ? 'n' : 'r');
        } else if (*s < 0x20 || *s == 0x7f) {
            n += (size_t)snprintf(buf + n, size - n, "\\x%02x", *s);
        } else if (s[0] == 0xc2 && s[1] >= 0x80 && (s[1] <= 0xa0 || s[1] == 0xad)) {
            n += (size_t)snprintf(buf + n, size - n, "\\x%02x", s[1]); /* U+0080-00A0, U+00AD */
            s++;
        } else {
            buf[n++] = (char)*s;
        }
    }
    buf[n++] = quote;
    buf[n] = '\0';
    return buf;
}

/* ---- the signal ---------------------------------------------------------------------- */

static double schedule(Instance *inst, int scheduled);

/* tcpa_fmi.signals.ReferenceParams.problems, message for message */
int model_configure(Instance *inst) {
    const Variables *v = V(inst);
    ModelState *s = S(inst);
    const char *names[10] = {"offset", "amplitude", "start_time", "period", "duty",
                             "frequency", "phase", "amplitude2", "frequency2", "hold"};
    const double values[10] = {v->offset, v->amplitude, v->start_time, v->period, v->duty,
                               v->frequency, v->phase, v->amplitude2, v->frequency2, v->hold};
    char text[2 * 4 * TCPA_STRING_SIZE];
    double levels[MAX_LEVELS];
    int i, kind = -1, n_levels = 0, found = 0;
    for (i = 0; i < 5; i++)
        if (strcmp(v->kind, KINDS[i]) == 0) kind = i;
    if (kind < 0) {
        tcpa_invalid_parameter(inst, "kind = %s must be one of step, pulse, sine, composite, multistep",
                               str_repr(text, sizeof(text), v->kind));
        found++;
    }
    for (i = 0; i < 10; i++) {
        if (!isfinite(values[i])) {
            tcpa_invalid_parameter(inst, "%s = %s must be finite", names[i], TCPA_REPR(values[i]));
            found++;
        }
    }
    if (found) return found;
    if (kind == KIND_PULSE) {
        if (v->period <= 0.0) {
            tcpa_invalid_parameter(inst, "period = %s must be > 0", TCPA_REPR(v->period));
            found++;
        }
        if (!(0.0 < v->duty && v->duty < 1.0)) {
            tcpa_invalid_parameter(inst, "duty = %s must be in (0, 1)", TCPA_REPR(v->duty));
            found++;
        }
    }
    if ((kind == KIND_SINE || kind == KIND_COMPOSITE) && (v->frequency < 0.0 || v->frequency2 < 0.0)) {
        tcpa_invalid_parameter(inst, "frequency = %s, frequency2 = %s must be >= 0", TCPA_REPR(v->frequency),
                               TCPA_REPR(v->frequency2));
        found++;
    }
    if (kind == KIND_MULTISTEP) {
        if (v->hold <= 0.0) {
            tcpa_invalid_parameter(inst, "hold = %s must be > 0", TCPA_REPR(v->hold));
            found++;
        }
        n_levels = parse_levels(v->levels, levels, MAX_LEVELS);
        if (n_levels < 0) {
            tcpa_invalid_parameter(inst, "levels = %s must be numbers separated by spaces",
                                   str_repr(text, sizeof(text), v->levels));
            found++;
        } else {
            int finite = n_levels > 0;
            for (i = 0; i < n_levels; i++)
                if (!isfinite(levels[i])) finite = 0;
            if (!finite) {
                tcpa_invalid_parameter(inst, "levels = %s must hold at least one finite number",
                                       str_repr(text, sizeof(text), v->levels));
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

/* Python's float floor division a // b (floatobject.c float_floor_div) */
static double floor_div(double a, double b) {
    double mod = fmod(a, b), div = (a - mod) / b, floordiv;
    if (mod != 0.0 && ((b < 0.0) != (mod < 0.0))) div -= 1.0;
    if (div != 0.0) {
        floordiv = floor(div);
        if (div - floordiv > 0.5) floordiv += 1.0;
    } else {
        floordiv = copysign(0.0, a / b);
    }
    return floordiv;
}

/* tcpa_fmi.signals.reference_value */
static double reference_value(const Variables *v, const ModelState *s, double t) {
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
        double index = floor_div(tau, v->hold);
        return s->levels[index < (double)(s->n_levels - 1) ? (int)index : s->n_levels - 1];
    }
    }
}

/* The segment reference_value is in at time t: -1 before the start; pulse 2 n (high) or
 * 2 n + 1 (low) in period n; multistep the level index; 0 otherwise.  Non-decreasing in t. */
static double segment_at(const Variables *v, const ModelState *s, double t) {
    double tau = t - v->start_time;
    if (tau < 0.0) return -1.0;
    if (s->kind == KIND_PULSE) {
        double phase = fmod(tau, v->period), n = nearbyint((tau - phase) / v->period);
        return 2.0 * n + (phase < v->duty * v->period ? 0.0 : 1.0);
    }
    if (s->kind == KIND_MULTISTEP) {
        double index = floor_div(tau, v->hold);
        return index < (double)(s->n_levels - 1) ? index : (double)(s->n_levels - 1);
    }
    return 0.0;
}

/* The segment after seg, or -2 if the signal has no further switching instant */
static double following_segment(const Variables *v, const ModelState *s, double seg) {
    (void)v;
    if (seg < 0.0) return 0.0;
    if (s->kind == KIND_PULSE) return seg + 1.0;
    if (s->kind == KIND_MULTISTEP && seg < (double)(s->n_levels - 1)) return seg + 1.0;
    return -2.0;
}

/* The first time after `after` at which segment_at reaches seg: the switching instant computed
 * from the parameters, moved by a few ulps if rounding puts the switch next to it. */
static double switching_time(const Variables *v, const ModelState *s, double seg, double after) {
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

/* Python's round(x, 9): x 1e9 rounded to the nearest integer, ties to even, on the exact
 * product (its rounding error from Dekker's two-product), then divided by 1e9, which rounds the
 * decimal k 10^-9 correctly as Python's strtod does.  Exact for |x| < 4.5e6. */
static double round_ns(double x) {
    const double scale = 1e9, split = 134217729.0; /* 2^27 + 1 */
    double p = x * scale, k, d, e, t, xh, xl, sh, sl;
    if (!(fabs(p) < 9007199254740992.0)) return x; /* nan, inf or |x| >= 9e6 s: x itself */
    t = split * x;
    xh = t - (t - x);
    xl = x - xh;
    t = split * scale;
    sh = t - (t - scale);
    sl = scale - sh;
    e = ((xh * sh - p) + xh * sl + xl * sh) + xl * sl; /* x * scale = p + e exactly */
    k = nearbyint(p);
    d = p - k;
    if (d == 0.5 || d == -0.5) {
        if (d > 0.0 && e > 0.0) k += 1.0;
        if (d < 0.0 && e < 0.0) k -= 1.0;
    } else if (d == 0.0 && (e == 0.5 || e == -0.5) && fmod(k, 2.0) != 0.0) {
        k += e > 0.0 ? 1.0 : -1.0;
    }
    return k / scale;
}

/* ME: hold the segment of time t (or the scheduled one, if the importer reached its instant up
 * to rounding) and schedule the next switching instant. */
static double schedule(Instance *inst, int scheduled) {
    const Variables *v = V(inst);
    ModelState *s = S(inst);
    double t = inst->core.time, seg = segment_at(v, s, t), next;
    if (scheduled && s->seg_next > seg) seg = s->seg_next;
    s->seg = seg;
    next = following_segment(v, s, seg);
    s->seg_next = next;
    s->t_next = next < -1.0 ? INFINITY : switching_time(v, s, next, t);
    return s->t_next;
}

void model_restart(Instance *inst) {
    ModelState *s = S(inst);
    s->t = inst->core.time;
    schedule(inst, 0);
}

void model_outputs(Instance *inst) { V(inst)->r = reference_value(V(inst), S(inst), S(inst)->t); }

int model_advance(Instance *inst, double t, double h) {
    S(inst)->t = round_ns(t + h);
    return 0;
}

TCPA_NO_CONTINUOUS_STATES

double model_event(Instance *inst) {
    const ModelState *s = S(inst);
    return schedule(inst, isfinite(s->t_next) && tcpa_time_reached(inst->core.time, s->t_next));
}

/* r from the time in the held segment: the formula where it is continuous, the held level where
 * it is piecewise constant */
void model_me_outputs(Instance *inst) {
    const Variables *v = V(inst);
    const ModelState *s = S(inst);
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
    V(inst)->r = r;
}
