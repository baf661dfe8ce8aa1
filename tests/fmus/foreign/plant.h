/* ForeignPlant's model, free of any FMI plumbing: a heated actuator whose position follows the electrical power,
 *
 *     position = G(s)[voltage^2],   G(s) = gain / (s^3 + c2 s^2 + c1 s + c0),
 *
 * with a coil-contact limit watched by one event indicator (position - contact_limit).  Written for the tcpa-fmi
 * tests as a stranger's FMU would be: its own names, its own code, only the FMI headers in common. */
#ifndef FOREIGN_PLANT_H
#define FOREIGN_PLANT_H

#define PLANT_STATES 3
#define PLANT_INDICATORS 1

/* Value references, shared by both FMI versions' model descriptions. */
enum {
    VR_TIME = 0,           /* FMI 3.0 only: the independent variable */
    VR_VOLTAGE = 1,        /* input [V] */
    VR_POSITION = 2,       /* output [%], the first state */
    VR_CONTACT = 3,        /* output Boolean: position above contact_limit */
    VR_GAIN = 4,           /* parameters (fixed) */
    VR_C0 = 5,
    VR_C1 = 6,
    VR_C2 = 7,
    VR_CONTACT_LIMIT = 8,
    VR_HALT_ON_CONTACT = 9, /* parameter Boolean: the simulation ends at the first contact */
    VR_S2 = 10,            /* the other two states (observable canonical form) */
    VR_S3 = 11,
    VR_DER_POSITION = 12,  /* their derivatives */
    VR_DER_S2 = 13,
    VR_DER_S3 = 14,
    VR_POWER = 15,         /* output: voltage^2 [V2] */
    VR_CONTACT_GAP = 16    /* local: the event indicator, position - contact_limit [%] */
};

typedef struct {
    double gain, c0, c1, c2, contact_limit;
    int halt_on_contact;
    double voltage;
    double x[PLANT_STATES];      /* position, s2, s3 */
    int contact;
    int halted;                  /* contact reached with halt_on_contact: the simulation is over */
    double time;
    double step;                 /* the step ad, bd are for; 0: none yet */
    double ad[PLANT_STATES][PLANT_STATES], bd[PLANT_STATES];
} Plant;

void plant_defaults(Plant *p);
/* 0, or 1 when the parameters cannot make a model (message in *why). */
int plant_check(const Plant *p, const char **why);
void plant_derivatives(const Plant *p, double *dx);
double plant_indicator(const Plant *p);
/* In event mode: the contact flag from the state after a crossing; returns 1 when the simulation must end. */
int plant_update_contact(Plant *p);
/* Advance the state over h [s] with the voltage held, exactly (ZOH); 0, or 1 when e^(A h) is not finite. */
int plant_advance(Plant *p, double h);
/* A real variable by value reference: 0, or 1 when vr is not a real. */
int plant_get_real(const Plant *p, unsigned vr, double *value);
int plant_set_real(Plant *p, unsigned vr, double value);

#endif
