/* ImcController: internal model control / feedforward (tcpa_fmi/controllers/imc.py, eqs. 34-39).
 *   G_D = b0/(s^3 + a2 s^2 + a1 s + a0), F = 1/(lambda s + 1)^3, G_C = F G_D^-1 = den(s)/(b0 (lambda s + 1)^3)
 *   e_M = y - G_D,d u (0 with feedforward),  u_c = G_C,d (r - e_M),  u = sat(u_c),  v = sqrt(u),
 *   y_desired = G_D,d G_C,d r (two feedforward copies),
 * G_C and G_D ZOH-discretised for the sample time (tcpa_fmi/design/imc.py: design_imc).
 * CS: one sample per communication step h (rediscretised when h changes, as the Python slave);
 * ME: a discrete block sampling r and y every Ts, holding its outputs in between.
 *
 * The stability check of G_D reports its poles as tcpa_fmi.design.imc.model_problems does with
 * numpy.roots: the eigenvalues of the companion matrix, in the order LAPACK's dgeev returns them
 * (balancing dgebal, then the double-shift QR of dlahqr with dlanv2's 2 x 2 standardisation,
 * ported below for matrices up to 3 x 3), each printed with "%.6g". */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "runtime.h"

typedef struct {
    TcpaLti g_c; /* G_C = F G_D^-1, input r - e_M (biproper) */
    TcpaLti g_d; /* G_D, input u (strictly proper) */
    double dt;   /* sample time the blocks are discretised for [s]; 0 before the first configure */
    double x_c[3], x_m[3], x_ff[3], x_yd[3];
    TcpaClock clock;    /* ME samples */
} ModelState;

const size_t MODEL_STATE_SIZE = sizeof(ModelState);

#define S(inst) ((ModelState *)(inst)->model)

/* ---- numpy.roots (LAPACK dgeev without eigenvectors) for companion matrices up to 3 x 3 ---- */

#define NMAX 3
#define H(i, j) h[(i) - 1][(j) - 1] /* 1-based, as in the Fortran */

static const double ULP = DBL_EPSILON;         /* dlamch('P') = 2^-52 */
static const double SAFMIN = DBL_MIN;          /* dlamch('S') = 2^-1022 */

static double fsign(double a, double b) { return signbit(b) ? -fabs(a) : fabs(a); } /* Fortran SIGN(a, b) */
static double dmax(double a, double b) { return a >= b ? a : b; }
static double dmin(double a, double b) { return a <= b ? a : b; }

static double dlapy2(double x, double y) {
    double xa = fabs(x), ya = fabs(y), w, z;
    if (isnan(x)) return x;
    if (isnan(y)) return y;
    w = dmax(xa, ya);
    z = dmin(xa, ya);
    if (z == 0.0 || w > DBL_MAX) return w;
    return w * sqrt(1.0 + (z / w) * (z / w));
}

/* BLAS dnrm2 as numpy's OpenBLAS computes it on x86-64: the sum of squares and its root in the
 * x87 extended format, rounded once to double */
static double dnrm2(int n, const double *x) {
    long double sum = 0.0L;
    int i;
    for (i = 0; i < n; i++) sum += (long double)x[i] * (long double)x[i];
    return (double)sqrtl(sum);
}

/* dlarfg: Householder reflector of order n for (alpha, x[0..n-2]) */
static void dlarfg(int n, double *alpha, double *x, double *tau) {
    const double safmin = DBL_MIN / (DBL_EPSILON * 0.5), rsafmn = 1.0 / safmin;
    double xnorm, beta;
    int knt = 0, j;
    if (n <= 1) {
        *tau = 0.0;
        return;
    }
    xnorm = dnrm2(n - 1, x);
    if (xnorm == 0.0) {
        *tau = 0.0;
        return;
    }
    beta = -fsign(dlapy2(*alpha, xnorm), *alpha);
    if (fabs(beta) < safmin) {
        do {
            knt++;
            for (j = 0; j < n - 1; j++) x[j] *= rsafmn;
            beta *= rsafmn;
            *alpha *= rsafmn;
        } while (fabs(beta) < safmin && knt < 20);
        xnorm = dnrm2(n - 1, x);
        beta = -fsign(dlapy2(*alpha, xnorm), *alpha);
    }
    *tau = (beta - *alpha) / beta;
    for (j = 0; j < n - 1; j++) x[j] *= 1.0 / (*alpha - beta);
    for (j = 0; j < knt; j++) beta *= safmin;
    *alpha = beta;
}

/* dlanv2: Schur factorisation of a real 2 x 2 block; the eigenvalues (rt1r, rt1i), (rt2r, rt2i) */
static void dlanv2(double *a, double *b, double *c, double *d, double *rt1r, double *rt1i, double *rt2r,
                   double *rt2i) {
    const double multpl = 4.0, eps = DBL_EPSILON;
    const double safmn2 = ldexp(1.0, (int)(log(DBL_MIN / eps) / log(2.0) / 2.0)), safmx2 = 1.0 / safmn2;
    double temp, p, bcmax, bcmis, scale, z, tau, sigma, cs, sn, aa, bb, cc, dd, sab, sac;
    int count;
    if (*c == 0.0) {
    } else if (*b == 0.0) {
        temp = *d;
        *d = *a;
        *a = temp;
        *b = -*c;
        *c = 0.0;
    } else if ((*a - *d) == 0.0 && fsign(1.0, *b) != fsign(1.0, *c)) {
    } else {
        temp = *a - *d;
        p = 0.5 * temp;
        bcmax = dmax(fabs(*b), fabs(*c));
        bcmis = dmin(fabs(*b), fabs(*c)) * fsign(1.0, *b) * fsign(1.0, *c);
        scale = dmax(fabs(p), bcmax);
        z = (p / scale) * p + (bcmax / scale) * bcmis;
        if (z >= multpl * eps) {
            /* real eigenvalues */
            z = p + fsign(sqrt(scale) * sqrt(z), p);
            *a = *d + z;
            *d = *d - (bcmax / z) * bcmis;
            *b = *b - *c;
            *c = 0.0;
        } else {
            /* complex or almost equal real eigenvalues: make the diagonal elements equal */
            count = 0;
            sigma = *b + *c;
            for (;;) {
                count++;
                scale = dmax(fabs(temp), fabs(sigma));
                if (scale >= safmx2) {
                    sigma *= safmn2;
                    temp *= safmn2;
                    if (count <= 20) continue;
                }
                if (scale <= safmn2) {
                    sigma *= safmx2;
                    temp *= safmx2;
                    if (count <= 20) continue;
                }
                break;
            }
            p = 0.5 * temp;
            tau = dlapy2(sigma, temp);
            cs = sqrt(0.5 * (1.0 + fabs(sigma) / tau));
            sn = -(p / (tau * cs)) * fsign(1.0, sigma);
            aa = *a * cs + *b * sn;
            bb = -*a * sn + *b * cs;
            cc = *c * cs + *d * sn;
            dd = -*c * sn + *d * cs;
            *a = aa * cs + cc * sn;
            *b = bb * cs + dd * sn;
            *c = -aa * sn + cc * cs;
            *d = -bb * sn + dd * cs;
            temp = 0.5 * (*a + *d);
            *a = temp;
            *d = temp;
            if (*c != 0.0) {
                if (*b != 0.0) {
                    if (fsign(1.0, *b) == fsign(1.0, *c)) {
                        /* real eigenvalues */
                        sab = sqrt(fabs(*b));
                        sac = sqrt(fabs(*c));
                        p = fsign(sab * sac, *c);
                        *a = temp + p;
                        *d = temp - p;
                        *b = *b - *c;
                        *c = 0.0;
                    }
                } else {
                    *b = -*c;
                    *c = 0.0;
                }
            }
        }
    }
    *rt1r = *a;
    *rt2r = *d;
    if (*c == 0.0) {
        *rt1i = 0.0;
        *rt2i = 0.0;
    } else {
        *rt1i = sqrt(fabs(*b)) * sqrt(fabs(*c));
        *rt2i = -*rt1i;
    }
}

/* dlascl('G'): multiply x[0..n-1] by cto/cfrom without over- or underflow */
static void dlascl(double cfrom, double cto, int n, double *x) {
    const double smlnum = SAFMIN, bignum = 1.0 / smlnum;
    double cfromc = cfrom, ctoc = cto, cfrom1, cto1, mul;
    int done, i;
    do {
        cfrom1 = cfromc * smlnum;
        if (cfrom1 == cfromc) {
            mul = ctoc / cfromc;
            done = 1;
        } else {
            cto1 = ctoc / bignum;
            if (cto1 == ctoc) {
                mul = ctoc;
                done = 1;
                cfromc = 1.0;
            } else if (fabs(cfrom1) > fabs(ctoc) && ctoc != 0.0) {
                mul = smlnum;
                done = 0;
                cfromc = cfrom1;
            } else if (fabs(cto1) > fabs(cfromc)) {
                mul = bignum;
                done = 0;
                ctoc = cto1;
            } else {
                mul = ctoc / cfromc;
                done = 1;
                if (mul == 1.0) return;
            }
        }
        for (i = 0; i < n; i++) x[i] *= mul;
    } while (!done);
}

/* dgebal('B') for a matrix without isolated eigenvalues (companion matrix of a polynomial with
 * a non-zero constant term): the norm-reducing diagonal scaling by powers of 2. */
static void dgebal_scale(int n, double h[NMAX][NMAX]) {
    const double sclfac = 2.0, factor = 0.95;
    const double sfmin1 = DBL_MIN / DBL_EPSILON, sfmax1 = 1.0 / sfmin1;
    const double sfmin2 = sfmin1 * sclfac, sfmax2 = 1.0 / sfmin2;
    double scale[NMAX], col[NMAX];
    int i, j, noconv = 1;
    for (i = 0; i < n; i++) scale[i] = 1.0;
    while (noconv) {
        noconv = 0;
        for (i = 0; i < n; i++) {
            double c, r, ca = 0.0, ra = 0.0, g, f, s;
            for (j = 0; j < n; j++) col[j] = h[j][i];
            c = dnrm2(n, col);
            r = dnrm2(n, h[i]);
            for (j = 0; j < n; j++) {
                if (fabs(h[j][i]) > ca) ca = fabs(h[j][i]);
                if (fabs(h[i][j]) > ra) ra = fabs(h[i][j]);
            }
            if (c == 0.0 || r == 0.0) continue;
            if (isnan(c + ca + r + ra)) return;
            g = r / sclfac;
            f = 1.0;
            s = c + r;
            while (c < g && dmax(f, dmax(c, ca)) < sfmax2 && dmin(r, dmin(g, ra)) > sfmin2) {
                f *= sclfac;
                c *= sclfac;
                ca *= sclfac;
                r /= sclfac;
                g /= sclfac;
                ra /= sclfac;
            }
            g = c / sclfac;
            while (g >= r && dmax(r, ra) < sfmax2 && dmin(dmin(f, c), dmin(g, ca)) > sfmin2) {
                f /= sclfac;
                c /= sclfac;
                g /= sclfac;
                ca /= sclfac;
                r *= sclfac;
                ra *= sclfac;
            }
            if ((c + r) >= factor * s) continue;
            if (f < 1.0 && scale[i] < 1.0 && f * scale[i] <= sfmin1) continue;
            if (f > 1.0 && scale[i] > 1.0 && scale[i] >= sfmax1 / f) continue;
            g = 1.0 / f;
            scale[i] *= f;
            noconv = 1;
            for (j = 0; j < n; j++) h[i][j] *= g;
            for (j = 0; j < n; j++) h[j][i] *= f;
        }
    }
}

/* dlahqr (wantt = wantz = false, ilo = 1, ihi = n): eigenvalues of an upper Hessenberg matrix.
 * Returns 0, or the index of an eigenvalue that did not converge. */
static int dlahqr(int n, double h[NMAX][NMAX], double *wr, double *wi) {
    const double dat1 = 0.75, dat2 = -0.4375;
    const int kexsh = 10;
    double smlnum, v[3];
    int i, l, k, m, its, itmax, kdefl = 0, i1, i2, nr, j;
    if (n == 0) return 0;
    if (n == 1) {
        wr[0] = H(1, 1);
        wi[0] = 0.0;
        return 0;
    }
    if (n >= 3) H(n, n - 2) = 0.0;
    smlnum = SAFMIN * ((double)n / ULP);
    itmax = 30 * (n > 10 ? n : 10);
    i = n;
    while (i >= 1) {
        int converged = 0;
        l = 1;
        for (its = 0; its <= itmax; its++) {
            double h11, h12, h21, h22, s, rt1r, rt1i, rt2r, rt2i, t1, t2, t3, v2, v3, sum;
            /* look for a single small subdiagonal element */
            for (k = i; k >= l + 1; k--) {
                double tst, ab, ba, aa, bb;
                if (fabs(H(k, k - 1)) <= smlnum) break;
                tst = fabs(H(k - 1, k - 1)) + fabs(H(k, k));
                if (tst == 0.0) {
                    if (k - 2 >= 1) tst += fabs(H(k - 1, k - 2));
                    if (k + 1 <= n) tst += fabs(H(k + 1, k));
                }
                if (fabs(H(k, k - 1)) <= ULP * tst) {
                    ab = dmax(fabs(H(k, k - 1)), fabs(H(k - 1, k)));
                    ba = dmin(fabs(H(k, k - 1)), fabs(H(k - 1, k)));
                    aa = dmax(fabs(H(k, k)), fabs(H(k - 1, k - 1) - H(k, k)));
                    bb = dmin(fabs(H(k, k)), fabs(H(k - 1, k - 1) - H(k, k)));
                    s = aa + ab;
                    if (ba * (ab / s) <= dmax(smlnum, ULP * (bb * (aa / s)))) break;
                }
            }
            l = k;
            if (l > 1) H(l, l - 1) = 0.0;
            if (l >= i - 1) {
                converged = 1;
                break;
            }
            kdefl++;
            i1 = l;
            i2 = i;
            if (kdefl % (2 * kexsh) == 0) {
                s = fabs(H(i, i - 1)) + fabs(H(i - 1, i - 2));
                h11 = dat1 * s + H(i, i);
                h12 = dat2 * s;
                h21 = s;
                h22 = h11;
            } else if (kdefl % kexsh == 0) {
                s = fabs(H(l + 1, l)) + fabs(H(l + 2, l + 1));
                h11 = dat1 * s + H(l, l);
                h12 = dat2 * s;
                h21 = s;
                h22 = h11;
            } else {
                h11 = H(i - 1, i - 1);
                h21 = H(i, i - 1);
                h12 = H(i - 1, i);
                h22 = H(i, i);
            }
            s = fabs(h11) + fabs(h12) + fabs(h21) + fabs(h22);
            if (s == 0.0) {
                rt1r = rt1i = rt2r = rt2i = 0.0;
            } else {
                double tr, det, rtdisc;
                h11 /= s;
                h21 /= s;
                h12 /= s;
                h22 /= s;
                tr = (h11 + h22) / 2.0;
                det = (h11 - tr) * (h22 - tr) - h12 * h21;
                rtdisc = sqrt(fabs(det));
                if (det >= 0.0) {
                    rt1r = tr * s;
                    rt2r = rt1r;
                    rt1i = rtdisc * s;
                    rt2i = -rt1i;
                } else {
                    rt1r = tr + rtdisc;
                    rt2r = tr - rtdisc;
                    if (fabs(rt1r - h22) <= fabs(rt2r - h22)) {
                        rt1r = rt1r * s;
                        rt2r = rt1r;
                    } else {
                        rt2r = rt2r * s;
                        rt1r = rt2r;
                    }
                    rt1i = rt2i = 0.0;
                }
            }
            /* look for two consecutive small subdiagonal elements */
            for (m = i - 2; m >= l; m--) {
                double h21s, h00, h01;
                h21s = H(m + 1, m);
                s = fabs(H(m, m) - rt2r) + fabs(rt2i) + fabs(h21s);
                h21s = H(m + 1, m) / s;
                v[0] = h21s * H(m, m + 1) + (H(m, m) - rt1r) * ((H(m, m) - rt2r) / s) - rt1i * (rt2i / s);
                v[1] = h21s * (H(m, m) + H(m + 1, m + 1) - rt1r - rt2r);
                v[2] = h21s * H(m + 2, m + 1);
                s = fabs(v[0]) + fabs(v[1]) + fabs(v[2]);
                v[0] /= s;
                v[1] /= s;
                v[2] /= s;
                if (m == l) break;
                h00 = fabs(H(m, m - 1)) * (fabs(v[1]) + fabs(v[2]));
                h01 = fabs(v[0]) * (fabs(H(m - 1, m - 1)) + fabs(H(m, m)) + fabs(H(m + 1, m + 1)));
                if (h00 <= ULP * h01) break;
            }
            /* double-shift QR step */
            for (k = m; k <= i - 1; k++) {
                nr = i - k + 1 < 3 ? i - k + 1 : 3;
                if (k > m)
                    for (j = 0; j < nr; j++) v[j] = H(k + j, k - 1);
                dlarfg(nr, &v[0], &v[1], &t1);
                if (k > m) {
                    H(k, k - 1) = v[0];
                    H(k + 1, k - 1) = 0.0;
                    if (k < i - 1) H(k + 2, k - 1) = 0.0;
                } else if (m > l) {
                    H(k, k - 1) = H(k, k - 1) * (1.0 - t1);
                }
                v2 = v[1];
                t2 = t1 * v2;
                if (nr == 3) {
                    v3 = v[2];
                    t3 = t1 * v3;
                    for (j = k; j <= i2; j++) {
                        sum = H(k, j) + v2 * H(k + 1, j) + v3 * H(k + 2, j);
                        H(k, j) = H(k, j) - sum * t1;
                        H(k + 1, j) = H(k + 1, j) - sum * t2;
                        H(k + 2, j) = H(k + 2, j) - sum * t3;
                    }
                    for (j = i1; j <= (k + 3 < i ? k + 3 : i); j++) {
                        sum = H(j, k) + v2 * H(j, k + 1) + v3 * H(j, k + 2);
                        H(j, k) = H(j, k) - sum * t1;
                        H(j, k + 1) = H(j, k + 1) - sum * t2;
                        H(j, k + 2) = H(j, k + 2) - sum * t3;
                    }
                } else if (nr == 2) {
                    for (j = k; j <= i2; j++) {
                        sum = H(k, j) + v2 * H(k + 1, j);
                        H(k, j) = H(k, j) - sum * t1;
                        H(k + 1, j) = H(k + 1, j) - sum * t2;
                    }
                    for (j = i1; j <= i; j++) {
                        sum = H(j, k) + v2 * H(j, k + 1);
                        H(j, k) = H(j, k) - sum * t1;
                        H(j, k + 1) = H(j, k + 1) - sum * t2;
                    }
                }
            }
        }
        if (!converged) return i;
        if (l == i) {
            wr[i - 1] = H(i, i);
            wi[i - 1] = 0.0;
        } else if (l == i - 1) {
            dlanv2(&H(i - 1, i - 1), &H(i - 1, i), &H(i, i - 1), &H(i, i), &wr[i - 2], &wi[i - 2], &wr[i - 1],
                   &wi[i - 1]);
        }
        kdefl = 0;
        i = l - 1;
    }
    return 0;
}

/* numpy.roots(p) for p[0..n_p-1], p[0] != 0, n_p <= 4: the roots (wr + i wi) in numpy's order,
 * the trailing zero coefficients' roots last.  Returns the number of roots, -1 if QR failed. */
static int np_roots(const double *p, int n_p, double *wr, double *wi) {
    const double smlnum = sqrt(SAFMIN) / ULP;
    double h[NMAX][NMAX], anrm = 0.0, cscale = 0.0;
    int trailing = 0, n, i, j;
    while (n_p - trailing > 1 && p[n_p - 1 - trailing] == 0.0) trailing++;
    n = n_p - trailing - 1;
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) h[i][j] = (i == j + 1) ? 1.0 : 0.0;
    for (j = 0; j < n; j++) h[0][j] = -p[j + 1] / p[0];
    /* dgeev: scale a matrix whose largest element is outside [sqrt(safmin)/eps, eps/sqrt(safmin)] */
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++)
            if (fabs(h[i][j]) > anrm || isnan(h[i][j])) anrm = fabs(h[i][j]);
    if (anrm > 0.0 && anrm < smlnum) cscale = smlnum;
    else if (anrm > 1.0 / smlnum) cscale = 1.0 / smlnum;
    if (cscale > 0.0)
        for (i = 0; i < n; i++) dlascl(anrm, cscale, n, h[i]);
    if (n > 1) dgebal_scale(n, h);
    if (dlahqr(n, h, wr, wi) != 0) return -1;
    if (cscale > 0.0) {
        dlascl(cscale, anrm, n, wr);
        dlascl(cscale, anrm, n, wi);
    }
    for (i = 0; i < trailing; i++) {
        wr[n + i] = 0.0;
        wi[n + i] = 0.0;
    }
    return n + trailing;
}

#undef H

/* tcpa_fmi.design.imc._fmt with numpy's complex dtype when any root is complex */
static void format_root(char *buf, size_t size, double re, double im) {
    if (fabs(im) < 1e-12)
        snprintf(buf, size, "%.6g", re);
    else
        snprintf(buf, size, "%.6g%+.6gj", re, im);
}

/* tcpa_fmi.design.imc.model_problems(num = (b0,), den = (1, a2, a1, a0), label = "a0, a1, a2")
 * for finite coefficients and b0 != 0: the poles in the closed right half plane */
static int pole_problems(Instance *inst) {
    const Variables *v = V(inst);
    const double den[4] = {1.0, v->a2, v->a1, v->a0};
    double wr[4], wi[4];
    char text[80];
    int n = np_roots(den, 4, wr, wi), i, found = 0;
    if (n < 0) {
        tcpa_invalid_parameter(inst, "a0, a1, a2: the poles of the model could not be computed");
        return 1;
    }
    for (i = 0; i < n; i++) {
        if (wr[i] >= 0.0) {
            format_root(text, sizeof(text), wr[i], wi[i]);
            tcpa_invalid_parameter(inst, "a0, a1, a2: pole at s = %s is not in the open left half plane (unstable model)",
                                   text);
            found++;
        }
    }
    return found;
}

/* ---- the controller ---------------------------------------------------------------- */

/* tcpa_fmi.controllers.imc.discretize: design_imc (F = 1/(lambda s + 1)^3 by numpy.polymul,
 * G_C = den / (b0 F_den)), then the ZOH of G_C and G_D; 0, or 1 with the failure logged */
static int discretize(Instance *inst, ModelState *s, double dt) {
    const Variables *v = V(inst);
    const double lam = v->lambda;
    const double plant_num[1] = {v->b0}, plant_den[4] = {1.0, v->a2, v->a1, v->a0};
    const double f_den[4] = {(lam * lam) * lam, lam * lam + (2.0 * lam) * lam, 2.0 * lam + lam, 1.0};
    double c_den[4];
    TcpaLti g_c, g_d;
    int i, status;
    for (i = 0; i < 4; i++) c_den[i] = v->b0 * f_den[i];
    status = tcpa_zoh_discretize(&g_c, plant_den, 4, c_den, 4, dt);
    if (status == 0) status = tcpa_zoh_discretize(&g_d, plant_num, 1, plant_den, 4, dt);
    if (status != 0) {
        tcpa_invalid_parameter(inst, "%s", tcpa_zoh_problem(status));
        return 1;
    }
    s->g_c = g_c;
    s->g_d = g_d;
    s->dt = dt;
    return 0;
}

/* tcpa_fmi.controllers.imc.ImcParams.problems, then the discretisation of the slave's configure */
int model_configure(Instance *inst) {
    const Variables *v = V(inst);
    ModelState *s = S(inst), next;
    const char *names[7] = {"lambda", "a0", "a1", "a2", "b0", "u_min", "u_max"};
    const double values[7] = {v->lambda, v->a0, v->a1, v->a2, v->b0, v->u_min, v->u_max};
    double dt;
    int i, sample = 0, found = 0;
    if (!(isfinite(v->Ts) && v->Ts > 0.0)) {
        tcpa_invalid_parameter(inst, "Ts = %s must be finite and > 0", TCPA_REPR(v->Ts));
        sample = 1;
    }
    for (i = 0; i < 7; i++) {
        if (!isfinite(values[i])) {
            tcpa_invalid_parameter(inst, "%s = %s must be finite", names[i], TCPA_REPR(values[i]));
            found++;
        }
    }
    if (found) return sample + found;
    if (v->lambda <= 0.0) {
        tcpa_invalid_parameter(inst, "lambda = %s must be > 0 (time constant of F = 1/(lambda s + 1)^3)",
                               TCPA_REPR(v->lambda));
        found++;
    }
    if (v->b0 == 0.0) {
        tcpa_invalid_parameter(inst, "b0 = 0: the model G_D has no input");
        found++;
    } else {
        found += pole_problems(inst);
    }
    if (!(v->u_max > v->u_min)) {
        tcpa_invalid_parameter(inst, "u_max = %s must be greater than u_min = %s", TCPA_REPR(v->u_max),
                               TCPA_REPR(v->u_min));
        found++;
    }
    if (v->u_min < 0.0) {
        tcpa_invalid_parameter(inst, "u_min = %s must be >= 0 (v = sqrt(u))", TCPA_REPR(v->u_min));
        found++;
    }
    if (found) return sample + found;
    /* the Python slave discretises for its current step (1 ms before the first); ME samples every Ts */
    dt = s->dt > 0.0 ? s->dt : (inst->is_me ? v->Ts : 0.001);
    if (!(isfinite(dt) && dt > 0.0)) return sample;
    next = *s;
    if (discretize(inst, &next, dt)) return sample + 1;
    if (sample) return sample;
    *s = next;
    return 0;
}

void model_restart(Instance *inst) {
    ModelState *s = S(inst);
    memset(s->x_c, 0, sizeof(s->x_c));
    memset(s->x_m, 0, sizeof(s->x_m));
    memset(s->x_ff, 0, sizeof(s->x_ff));
    memset(s->x_yd, 0, sizeof(s->x_yd));
    tcpa_clock_start(&s->clock, inst->core.time);
}

/* tcpa_fmi.controllers.imc.imc_output */
void model_outputs(Instance *inst) {
    Variables *v = V(inst);
    const ModelState *s = S(inst);
    double e_m = v->feedforward ? 0.0 : v->y - tcpa_lti_output(&s->g_d, s->x_m, 0.0);
    double u_c = tcpa_lti_output(&s->g_c, s->x_c, v->r - e_m);
    double u = tcpa_saturate(u_c, v->u_min, v->u_max);
    v->e_M = e_m;
    v->u_c = u_c;
    v->u = u;
    v->v = sqrt(u);
    v->y_desired = tcpa_lti_output(&s->g_d, s->x_yd, 0.0);
}

/* tcpa_fmi.controllers.imc.imc_update with this sample's outputs (the slave rediscretises first
 * if the step differs from the one the blocks were computed for) */
int model_advance(Instance *inst, double t, double h) {
    const Variables *v = V(inst);
    ModelState *s = S(inst);
    double u_ff;
    (void)t;
    if (h != s->dt) {
        ModelState next = *s;
        if (discretize(inst, &next, h)) return 1;
        *s = next;
    }
    u_ff = tcpa_lti_output(&s->g_c, s->x_ff, v->r);
    tcpa_lti_step(&s->g_c, s->x_c, v->r - v->e_M);
    tcpa_lti_step(&s->g_d, s->x_m, v->u);
    tcpa_lti_step(&s->g_c, s->x_ff, v->r);
    tcpa_lti_step(&s->g_d, s->x_yd, u_ff);
    return 0;
}

TCPA_NO_CONTINUOUS_STATES

/* A sample: outputs from the inputs of this instant (held until the next sample), then the
 * state update over Ts; the next sample is t0 + k Ts (counted, not accumulated). */
double model_event(Instance *inst) {
    model_outputs(inst);
    model_advance(inst, inst->core.time, V(inst)->Ts);
    return tcpa_clock_advance(&S(inst)->clock, V(inst)->Ts, inst->core.time);
}

void model_me_outputs(Instance *inst) { (void)inst; }
