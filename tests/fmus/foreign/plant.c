/* ForeignPlant's model (see plant.h). */
#include "plant.h"

#include <math.h>
#include <string.h>

#define AUG (PLANT_STATES + 1)

/* Start values a build may change (tests/fmus/foreign/build.py writes the model description to match). */
#ifndef FOREIGN_CONTACT_LIMIT
#define FOREIGN_CONTACT_LIMIT 20.0
#endif
#ifndef FOREIGN_HALT_ON_CONTACT
#define FOREIGN_HALT_ON_CONTACT 0
#endif
#define TAYLOR_DEGREE 16

void plant_defaults(Plant *p) {
    memset(p, 0, sizeof(*p));
    p->gain = 94.44; /* the thesis's fit of its AGposs 100/2 actuator */
    p->c0 = 836.9;
    p->c1 = 2269.0;
    p->c2 = 92.5;
    p->contact_limit = FOREIGN_CONTACT_LIMIT;
    p->halt_on_contact = FOREIGN_HALT_ON_CONTACT;
}

int plant_check(const Plant *p, const char **why) {
    const double values[5] = {p->gain, p->c0, p->c1, p->c2, p->contact_limit};
    int i;
    for (i = 0; i < 5; i++) {
        if (!isfinite(values[i])) {
            *why = "gain, c0, c1, c2 and contact_limit must be finite";
            return 1;
        }
    }
    if (p->gain == 0.0) {
        *why = "gain = 0: the voltage does not move the actuator";
        return 1;
    }
    return 0;
}

static double power(const Plant *p) { return p->voltage * p->voltage; }

/* dx/dt = A x + B u in observable canonical form: position = x1. */
void plant_derivatives(const Plant *p, double *dx) {
    dx[0] = -p->c2 * p->x[0] + p->x[1];
    dx[1] = -p->c1 * p->x[0] + p->x[2];
    dx[2] = -p->c0 * p->x[0] + p->gain * power(p);
}

double plant_indicator(const Plant *p) { return p->x[0] - p->contact_limit; }

int plant_update_contact(Plant *p) {
    const double z = plant_indicator(p);
    int was = p->contact;
    if (z > 0.0) {
        p->contact = 1;
    } else if (z < 0.0) {
        p->contact = 0;
    } else { /* on the limit: the side it is heading to */
        double dx[PLANT_STATES];
        plant_derivatives(p, dx);
        p->contact = dx[0] > 0.0;
    }
    if (p->contact && !was && p->halt_on_contact) p->halted = 1;
    return p->halted;
}

/* e^m of an AUG x AUG matrix: scaled until its 1-norm is at most 1/4, Taylor series, squared back. */
static int expm(double m[AUG][AUG], double e[AUG][AUG]) {
    double scaled[AUG][AUG], term[AUG][AUG], next[AUG][AUG], norm = 0.0;
    int i, j, k, l, squarings = 0;
    for (j = 0; j < AUG; j++) {
        double column = 0.0;
        for (i = 0; i < AUG; i++) column += fabs(m[i][j]);
        if (column > norm) norm = column;
    }
    if (!isfinite(norm)) return 1;
    while (norm > 0.25 && squarings < 2000) {
        norm /= 2.0;
        squarings++;
    }
    for (i = 0; i < AUG; i++)
        for (j = 0; j < AUG; j++) {
            scaled[i][j] = ldexp(m[i][j], -squarings);
            term[i][j] = e[i][j] = (i == j) ? 1.0 : 0.0;
        }
    for (k = 1; k <= TAYLOR_DEGREE; k++) {
        for (i = 0; i < AUG; i++)
            for (j = 0; j < AUG; j++) {
                double sum = 0.0;
                for (l = 0; l < AUG; l++) sum += term[i][l] * scaled[l][j];
                next[i][j] = sum / k;
            }
        for (i = 0; i < AUG; i++)
            for (j = 0; j < AUG; j++) {
                term[i][j] = next[i][j];
                e[i][j] += term[i][j];
            }
    }
    for (k = 0; k < squarings; k++) {
        for (i = 0; i < AUG; i++)
            for (j = 0; j < AUG; j++) {
                double sum = 0.0;
                for (l = 0; l < AUG; l++) sum += e[i][l] * e[l][j];
                next[i][j] = sum;
            }
        memcpy(e, next, sizeof(next));
    }
    for (i = 0; i < AUG; i++)
        for (j = 0; j < AUG; j++)
            if (!isfinite(e[i][j])) return 1;
    return 0;
}

/* ad = e^(A h), bd = integral_0^h e^(A s) ds B: the top rows of e^([A B; 0 0] h). */
static int discretize(Plant *p, double h) {
    double m[AUG][AUG], e[AUG][AUG];
    int i, j;
    memset(m, 0, sizeof(m));
    m[0][0] = -p->c2 * h;
    m[1][0] = -p->c1 * h;
    m[2][0] = -p->c0 * h;
    m[0][1] = h;
    m[1][2] = h;
    m[2][3] = p->gain * h;
    if (expm(m, e)) return 1;
    for (i = 0; i < PLANT_STATES; i++) {
        for (j = 0; j < PLANT_STATES; j++) p->ad[i][j] = e[i][j];
        p->bd[i] = e[i][PLANT_STATES];
    }
    p->step = h;
    return 0;
}

int plant_advance(Plant *p, double h) {
    double next[PLANT_STATES];
    const double u = power(p);
    int i;
    if (h != p->step && discretize(p, h)) return 1;
    for (i = 0; i < PLANT_STATES; i++)
        next[i] = ((p->ad[i][0] * p->x[0] + p->ad[i][1] * p->x[1]) + p->ad[i][2] * p->x[2]) + p->bd[i] * u;
    for (i = 0; i < PLANT_STATES; i++) p->x[i] = next[i];
    p->time += h;
    return 0;
}

int plant_get_real(const Plant *p, unsigned vr, double *value) {
    double dx[PLANT_STATES];
    switch (vr) {
    case VR_TIME: *value = p->time; return 0;
    case VR_VOLTAGE: *value = p->voltage; return 0;
    case VR_POSITION: *value = p->x[0]; return 0;
    case VR_S2: *value = p->x[1]; return 0;
    case VR_S3: *value = p->x[2]; return 0;
    case VR_GAIN: *value = p->gain; return 0;
    case VR_C0: *value = p->c0; return 0;
    case VR_C1: *value = p->c1; return 0;
    case VR_C2: *value = p->c2; return 0;
    case VR_CONTACT_LIMIT: *value = p->contact_limit; return 0;
    case VR_POWER: *value = power(p); return 0;
    case VR_CONTACT_GAP: *value = plant_indicator(p); return 0;
    case VR_DER_POSITION:
    case VR_DER_S2:
    case VR_DER_S3:
        plant_derivatives(p, dx);
        *value = dx[vr - VR_DER_POSITION];
        return 0;
    default: return 1;
    }
}

int plant_set_real(Plant *p, unsigned vr, double value) {
    switch (vr) {
    case VR_VOLTAGE: p->voltage = value; return 0;
    case VR_GAIN: p->gain = value; break;
    case VR_C0: p->c0 = value; break;
    case VR_C1: p->c1 = value; break;
    case VR_C2: p->c2 = value; break;
    case VR_CONTACT_LIMIT: p->contact_limit = value; return 0;
    default: return 1;
    }
    p->step = 0.0; /* a coefficient changed: discretize anew */
    return 0;
}
