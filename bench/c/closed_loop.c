/*
 * Hand-written closed loop of the 2-link arm: the benchmark's C baseline.
 *
 * The same discrete closed loop as sim/engine.py, written out by hand:
 * z = [x, xi], t_k = k dt; u_k = output(x_k, xi_k, ref(t_k)) is held over
 * the step, then one classic RK4 step of
 *     dx/dt  = f(x, u_k, p)                      (plant, uniform rods, mp = 0)
 *     dxi/dt = integrand(x, xi, ref(t_k + tau), u_k)
 * with stage offsets tau = 0, dt/2, dt/2, dt.
 *
 * Every expression is written in the operation order of the model CasADi
 * generated (generated/arm2/arm2.c: f, M, V, G) and of the engine's step
 * function, so that the floating-point results can match the engine bit for
 * bit. Terms the engine multiplies by the payload mp are left out: the
 * baseline requires mp = 0 (adding an exact zero changes nothing). The
 * controllers evaluate M, V, G at the nominal parameters pn; the plant at p.
 *
 * Exported functions (all return 0, or -1 for an unknown argument):
 *   bench_run_ismc (x0[4], r[8], p[6], pn[6], gains[6] = [alpha1 (2), alpha2 (2),
 *                   delta (2)], N, dt, x_out, u_out, xi_out)
 *   bench_run_lqrt (x0[4], r[8], p[6], K[2x6], N, dt, x_out, u_out, xi_out)
 *   bench_run_oismc(x0[4], r[8], p[6], K[2x4], F[2x4], A[4x4], B[4x2], delta[2],
 *                   N, dt, x_out, u_out, xi_out)
 * Matrices are row-major. x_out is (N+1) x 4, u_out N x 2, both row-major;
 * xi_out, (N+1) x n_xi, may be NULL. r holds [c, a, w, phi] per link, so
 * q_r = c + a sin(w t + phi).
 *
 * Build: gcc -O3 -shared -fPIC closed_loop.c -o closed_loop.so -lm
 */
#include <math.h>
#include <stddef.h>

#define THIRD (1.0 / 3.0)
#define INLINE static inline __attribute__((always_inline))

enum law { ISMC = 0, LQRT = 1, OISMC = 2 };

/* Controller data for one run. */
typedef struct {
    const double *pn;     /* nominal parameters of the model terms (ISMC) */
    const double *alpha1, *alpha2, *delta;   /* per link */
    const double *K;      /* LQRT 2x6, OISMC 2x4 */
    const double *F, *A, *B;
} law_t;

/* Reference of both links at time t: q_r, dq_r, ddq_r. */
typedef struct { double q[2], dq[2], ddq[2]; } ref_t;

INLINE double sign_of(double s) { return s < 0 ? -1.0 : (s > 0 ? 1.0 : s); }

INLINE void reference(const double *r, double t, ref_t *ref) {
    for (int i = 0; i < 2; ++i) {
        const double c = r[4 * i], a = r[4 * i + 1], w = r[4 * i + 2], phi = r[4 * i + 3];
        const double arg = w * t + phi, sn = sin(arg), aw = a * w;
        ref->q[i] = c + a * sn;
        ref->dq[i] = aw * cos(arg);
        ref->ddq[i] = -((aw * w) * sn);
    }
}

/* ---- plant: f(x, tau, p) = [dq; M^-1 (tau - V - G)] (generated f's order) ---- */
INLINE void plant(const double *x, const double *tau, const double *p, double *dx) {
    const double m1 = p[0], m2 = p[1], l1 = p[2], l2 = p[3], g = p[5];
    const double q1 = x[0], q2 = x[1], dq1 = x[2], dq2 = x[3];
    const double c2 = cos(q2), s2 = sin(q2), c1 = cos(q1), c12 = cos(q1 + q2);
    const double l1s = l1 * l1, l2s = l2 * l2;
    const double M22 = l2s * (THIRD * m2);
    const double M11 = (((THIRD * l1s) * m1 + l1s * m2) + (THIRD * l2s) * m2)
                       + ((l1 * l2) * m2) * c2;
    const double M12 = l2 * (((THIRD * l2) * m2) + ((0.5 * l1) * m2) * c2);
    const double det = M11 * M22 - M12 * M12;
    const double G1 = g * ((((0.5 * l1) * m1) * c1 + (l1 * m2) * c1) + ((0.5 * l2) * m2) * c12);
    const double rhs1 = (tau[0] - G1) + (((dq2 * l1) * l2) * (dq1 * m2 + (0.5 * dq2) * m2)) * s2;
    const double h2 = 0.5 * m2;
    const double rhs2 = (tau[1] - ((g * l2) * h2) * c12) - ((((dq1 * dq1) * l1) * l2) * h2) * s2;
    const double a12 = M12 / det;
    dx[0] = dq1;
    dx[1] = dq2;
    dx[2] = (M22 / det) * rhs1 - a12 * rhs2;
    dx[3] = (M11 / det) * rhs2 - a12 * rhs1;
}

/* ---- model terms of the controllers (generated M, V, G's order, mp = 0) ---- */
INLINE void model_M(const double *q, const double *p, double M[3]) {
    const double m1 = p[0], m2 = p[1], l1 = p[2], l2 = p[3];
    const double l1s = l1 * l1, l2s = l2 * l2, c2 = cos(q[1]);
    M[0] = (((THIRD * l1s) * m1 + l1s * m2) + (THIRD * l2s) * m2) + ((l1 * l2) * m2) * c2;
    M[1] = l2 * (((THIRD * l2) * m2) + ((0.5 * l1) * m2) * c2);   /* M12 = M21 */
    M[2] = l2s * (THIRD * m2);
}

INLINE void model_V(const double *q, const double *dq, const double *p, double V[2]) {
    const double m2 = p[1], l1 = p[2], l2 = p[3], s2 = sin(q[1]);
    V[0] = -((((dq[1] * l1) * l2) * (dq[0] * m2 + (0.5 * dq[1]) * m2)) * s2);
    V[1] = ((((dq[0] * dq[0]) * l1) * l2) * (0.5 * m2)) * s2;
}

INLINE void model_G(const double *q, const double *p, double G[2]) {
    const double m1 = p[0], m2 = p[1], l1 = p[2], l2 = p[3], g = p[5];
    const double c1 = cos(q[0]), c12 = cos(q[0] + q[1]);
    G[0] = g * ((((0.5 * l1) * m1) * c1 + (l1 * m2) * c1) + ((0.5 * l2) * m2) * c12);
    G[1] = ((g * l2) * (0.5 * m2)) * c12;
}

/* ---- ISMC: xi = [int e (2), s0 (2)] ---- */
INLINE void ismc_output(const law_t *L, const double *x, const double *xi, const ref_t *ref,
                        double *u) {
    const double *q = x, *dq = x + 2, *pn = L->pn;
    double e[2], de[2], v[2], M[3], V[2], G[2];
    for (int i = 0; i < 2; ++i) {
        e[i] = ref->q[i] - q[i];
        de[i] = ref->dq[i] - dq[i];
        v[i] = (ref->ddq[i] + L->alpha1[i] * de[i]) + L->alpha2[i] * e[i];
    }
    model_M(q, pn, M);
    model_V(q, dq, pn, V);
    model_G(q, pn, G);
    /* u_eq = (M v + V) + G, then the switching term */
    const double ueq1 = ((M[0] * v[0] + M[1] * v[1]) + V[0]) + G[0];
    const double ueq2 = ((M[1] * v[0] + M[2] * v[1]) + V[1]) + G[1];
    const double s1 = ((de[0] + L->alpha1[0] * e[0]) + L->alpha2[0] * xi[0]) - xi[2];
    const double s2 = ((de[1] + L->alpha1[1] * e[1]) + L->alpha2[1] * xi[1]) - xi[3];
    u[0] = ueq1 + L->delta[0] * sign_of(s1);
    u[1] = ueq2 + L->delta[1] * sign_of(s2);
}

INLINE void ismc_integrand(const double *x, const ref_t *ref, double *dxi) {
    dxi[0] = ref->q[0] - x[0];
    dxi[1] = ref->q[1] - x[1];
    dxi[2] = 0.0;
    dxi[3] = 0.0;
}

/* ---- LQRT: u = -K [x; xi], xi = int (q_r - q) ---- */
INLINE void lqrt_output(const law_t *L, const double *x, const double *xi, double *u) {
    const double z[6] = {x[0], x[1], x[2], x[3], xi[0], xi[1]};
    for (int i = 0; i < 2; ++i) {
        double acc = L->K[6 * i] * z[0];
        for (int j = 1; j < 6; ++j) acc += L->K[6 * i + j] * z[j];
        u[i] = -acc;
    }
}

/* ---- OISMC: e = x - x_r, u_o = -K e, s = F e - xi[2:] - xi[:2] ---- */
INLINE void oismc_error(const double *x, const ref_t *ref, double *e) {
    e[0] = x[0] - ref->q[0];
    e[1] = x[1] - ref->q[1];
    e[2] = x[2] - ref->dq[0];
    e[3] = x[3] - ref->dq[1];
}

INLINE void matvec(const double *Mat, int rows, int cols, const double *v, double *out) {
    for (int i = 0; i < rows; ++i) {
        double acc = Mat[cols * i] * v[0];
        for (int j = 1; j < cols; ++j) acc += Mat[cols * i + j] * v[j];
        out[i] = acc;
    }
}

INLINE void oismc_nominal(const law_t *L, const double *e, double *uo) {
    double Ke[2];
    matvec(L->K, 2, 4, e, Ke);
    uo[0] = -Ke[0];
    uo[1] = -Ke[1];
}

INLINE void oismc_output(const law_t *L, const double *x, const double *xi, const ref_t *ref,
                         double *u) {
    double e[4], uo[2], Fe[2];
    oismc_error(x, ref, e);
    oismc_nominal(L, e, uo);
    matvec(L->F, 2, 4, e, Fe);
    for (int i = 0; i < 2; ++i) {
        const double s = (Fe[i] - xi[2 + i]) - xi[i];
        u[i] = uo[i] - L->delta[i] * sign_of(s);
    }
}

INLINE void oismc_integrand(const law_t *L, const double *x, const ref_t *ref, double *dxi) {
    double e[4], uo[2], Ae[4], Bu[4], rate[4], Fr[2];
    oismc_error(x, ref, e);
    oismc_nominal(L, e, uo);
    matvec(L->A, 4, 4, e, Ae);
    matvec(L->B, 4, 2, uo, Bu);
    for (int i = 0; i < 4; ++i) rate[i] = Ae[i] + Bu[i];
    matvec(L->F, 2, 4, rate, Fr);
    dxi[0] = Fr[0];
    dxi[1] = Fr[1];
    dxi[2] = 0.0;
    dxi[3] = 0.0;
}

/* ---- the closed loop ---- */
INLINE int n_states(int law) { return law == LQRT ? 2 : 4; }

INLINE void output(int law, const law_t *L, const double *z, const ref_t *ref, double *u) {
    if (law == ISMC) ismc_output(L, z, z + 4, ref, u);
    else if (law == LQRT) lqrt_output(L, z, z + 4, u);
    else oismc_output(L, z, z + 4, ref, u);
}

/* dz/dt at stage state w with the reference at the stage time. */
INLINE void rhs(int law, const law_t *L, const double *w, const double *u, const double *p,
                const ref_t *ref, double *dw) {
    plant(w, u, p, dw);
    if (law == ISMC) ismc_integrand(w, ref, dw + 4);
    else if (law == LQRT) { dw[4] = ref->q[0] - w[0]; dw[5] = ref->q[1] - w[1]; }
    else oismc_integrand(L, w, ref, dw + 4);
}

INLINE void initial_state(int law, const law_t *L, const double *x0, const double *r,
                          double *xi) {
    for (int i = 0; i < 4; ++i) xi[i] = 0.0;
    if (law == OISMC) {          /* xi = [0, F e(0)] */
        ref_t ref0;
        double e[4], Fe[2];
        reference(r, 0.0, &ref0);
        oismc_error(x0, &ref0, e);
        matvec(L->F, 2, 4, e, Fe);
        xi[2] = Fe[0];
        xi[3] = Fe[1];
    }
}

INLINE int run(int law, const law_t *L, const double *x0, const double *r, const double *p,
               long N, double dt, double *x_out, double *u_out, double *xi_out) {
    if (N < 0 || !(dt > 0) || p[4] != 0.0) return -1;
    const int nz = 4 + n_states(law);
    const double h = dt / 2, h6 = dt / 6;
    double z[8], zs[8], k1[8], k2[8], k3[8], k4[8], u[2];
    ref_t ref0, refh, ref1;
    for (int i = 0; i < 4; ++i) z[i] = x0[i];
    initial_state(law, L, x0, r, z + 4);
    for (long k = 0;; ++k) {
        for (int i = 0; i < 4; ++i) x_out[4 * k + i] = z[i];
        if (xi_out)
            for (int i = 4; i < nz; ++i) xi_out[(nz - 4) * k + i - 4] = z[i];
        if (k == N) break;
        const double t = dt * (double)k;
        reference(r, t, &ref0);
        output(law, L, z, &ref0, u);
        u_out[2 * k] = u[0];
        u_out[2 * k + 1] = u[1];
        reference(r, t + h, &refh);
        reference(r, t + dt, &ref1);
        rhs(law, L, z, u, p, &ref0, k1);
        for (int i = 0; i < nz; ++i) zs[i] = z[i] + h * k1[i];
        rhs(law, L, zs, u, p, &refh, k2);
        for (int i = 0; i < nz; ++i) zs[i] = z[i] + h * k2[i];
        rhs(law, L, zs, u, p, &refh, k3);
        for (int i = 0; i < nz; ++i) zs[i] = z[i] + dt * k3[i];
        rhs(law, L, zs, u, p, &ref1, k4);
        for (int i = 0; i < nz; ++i)
            z[i] = z[i] + h6 * (((k1[i] + 2 * k2[i]) + 2 * k3[i]) + k4[i]);
    }
    return 0;
}

int bench_run_ismc(const double *x0, const double *r, const double *p, const double *pn,
                   const double *gains, long N, double dt, double *x_out, double *u_out,
                   double *xi_out) {
    if (pn[4] != 0.0) return -1;
    law_t L = {pn, gains, gains + 2, gains + 4, NULL, NULL, NULL, NULL};
    return run(ISMC, &L, x0, r, p, N, dt, x_out, u_out, xi_out);
}

int bench_run_lqrt(const double *x0, const double *r, const double *p, const double *K,
                   long N, double dt, double *x_out, double *u_out, double *xi_out) {
    law_t L = {NULL, NULL, NULL, NULL, K, NULL, NULL, NULL};
    return run(LQRT, &L, x0, r, p, N, dt, x_out, u_out, xi_out);
}

int bench_run_oismc(const double *x0, const double *r, const double *p, const double *K,
                    const double *F, const double *A, const double *B, const double *delta, long N,
                    double dt, double *x_out, double *u_out, double *xi_out) {
    law_t L = {NULL, NULL, NULL, delta, K, F, A, B};
    return run(OISMC, &L, x0, r, p, N, dt, x_out, u_out, xi_out);
}
