/*
 * Hand-written closed loop of the 2-link arm: the benchmark's scalar C baseline.
 *
 * The discrete closed loop of sim/engine/graph.py, written out by hand for the three laws
 * of the paper (ISMC, LQRT, OISMC) with the study's measures of
 * sim/engine/online_metrics.py accumulated in the loop. With t_k = k dt:
 *
 *     u_k     = output(x_k + n_x,k, xi_k, ref(t_k))                 (held over the step)
 *     [x; xi] <- RK4 over [t_k, t_k + dt] of
 *                dx/dt  = f(x, u_k + d(t) + tau_w,k, p)            (plant, eq. 3)
 *                dxi/dt = integrand(x + n_x,k, xi, ref(t), u_k)
 *     acc     <- the measures of the torque u_k and of the sample x_{k+1}
 *
 * with stage offsets tau = 0, dt/2, dt/2, dt, the disturbance
 * d_i(t) = step_i [t_k >= t_on_i] + sine_i sin(omega_i t) and the exogenous row
 * w_k = [n_q (2), n_dq (2), tau_w (2)] (measurement noise and a torque). The hardware is the
 * ideal one (no torque limit, no friction), as in the study and the robustness workload.
 *
 * Every expression is written in the operation order of the model CasADi generated
 * (generated/arm2/arm2.c: f, M, V, G) and of the engine's step, so that the results equal
 * the engine's bit for bit. What the compiler can do better than a generic step, it is
 * allowed to: the parameters are locals (their products are hoisted out of the loop), the
 * trigonometry of x_k is shared by the law and the first RK4 stage (without noise), the
 * reference at t_{k+1} is computed once for the measures and the next step, and the
 * disturbance and the noise are compiled in only when asked for:
 *
 *     -DWITH_DISTURBANCE=0|1   the torque disturbance d(t) (default 1)
 *     -DWITH_NOISE=0|1         the exogenous rows w_k (default 1)
 *     -DWITH_MEASURES=MASK     which measures (default 31, all): 1 MSE and ECI, 2 step
 *                              characteristics, 4 chattering, 8 maximum error, 16 the
 *                              divergence test (a run stops at the step it diverges)
 *
 * The carried state z has the engine's layout (sim/engine/layout.py sample_layout):
 *     z = [k, x (4), xi (n_xi), u_last (2), acc (33)]
 * with acc = [e2, u2, tv, sign_changes, sign_last, reversals, dsign_last, max_error,
 * before_lo, before_hi, after_out, rel_max, rel_min, tail_sum, y0 (2 each), tail_count, bad,
 * valid], so that the engine's own finalize() turns it into the run's measures.
 *
 * Exported (returns the steps taken, fewer than N only when the run diverged; -1 for a bad
 * argument):
 *   long bench_run(int law, const double *x0, const double *p, const double *pn,
 *                  const double *r, const double *d, const double *m, const double *gains,
 *                  const double *w, long N, double dt, double *z_end, double *x_out,
 *                  double *u_out)
 * law 0 ISMC (gains = [alpha1 (2), alpha2 (2), delta (2)]), 1 LQRT (gains = K, 2x6), 2 OISMC
 * (gains = [K_o (2x4), F (2x4), A (4x4), B (4x2), delta (2)]); matrices row-major. p, pn: the
 * plant's and the law's parameters [m1, m2, l1, l2, mp, g]; r = [offset, amplitude, omega,
 * phase] per link; d = [step, t_on, sine, omega] per joint (ignored without disturbance);
 * m = [tail_start, max_error_from, bound]; w: N rows of 6 (ignored without noise; NULL: 0).
 * x_out ((N+1) x 4) and u_out (N x 2) may be NULL. z_end receives z after the last step.
 */
#include <math.h>
#include <stddef.h>
#include <string.h>

#ifndef WITH_DISTURBANCE
#define WITH_DISTURBANCE 1
#endif
#ifndef WITH_NOISE
#define WITH_NOISE 1
#endif
#ifndef WITH_MEASURES
#define WITH_MEASURES 31
#endif
#define MSE_ECI (WITH_MEASURES & 1)
#define STEP_CHARACTERISTICS (WITH_MEASURES & 2)
#define CHATTERING (WITH_MEASURES & 4)
#define MAX_ERROR (WITH_MEASURES & 8)
#define DIVERGENCE (WITH_MEASURES & 16)

#define THIRD (1.0 / 3.0)
#define INLINE static inline __attribute__((always_inline))
#define N_ACC 33

enum law { ISMC = 0, LQRT = 1, OISMC = 2 };

typedef struct { double m1, m2, l1, l2, mp, g; } params_t;
/* cos q1, cos q2, sin q2, cos(q1 + q2): all the model needs */
typedef struct { double c1, c2, s2, c12; } trig_t;
/* references of both links at one instant */
typedef struct { double q[2], dq[2], ddq[2]; } ref_t;

typedef struct {
    int law, nxi;
    params_t p, pn;
    double r[8], d[8];
    double a1[2], a2[2], delta[2];           /* ISMC; delta also OISMC */
    double K[12], F[8], A[16], B[8];         /* LQRT K 2x6; OISMC K_o 2x4, F, A, B */
} loop_t;

/* the measures of sim/engine/online_metrics.py */
typedef struct {
    double e2[2], u2[2], tv[2], sign_changes[2], sign_last[2], reversals[2], dsign_last[2],
        max_error[2], before_lo[2], before_hi[2], after_out[2], rel_max[2], rel_min[2],
        tail_sum[2], y0[2], tail_count, bad, valid;
} acc_t;
_Static_assert(sizeof(acc_t) == N_ACC * sizeof(double), "acc_t is the engine's acc block");

INLINE double sign_of(double s) { return s < 0 ? -1.0 : (s > 0 ? 1.0 : s); }

INLINE params_t read_params(const double *p) {
    params_t out = {p[0], p[1], p[2], p[3], p[4], p[5]};
    return out;
}

INLINE trig_t trig(double q1, double q2) {
    trig_t t = {cos(q1), cos(q2), sin(q2), cos(q1 + q2)};
    return t;
}

/* q_r = c + a sin(w t + phi), dq_r = (a w) cos(.), ddq_r = -((a w) w) sin(.) */
INLINE void reference(const double *r, double t, ref_t *ref) {
    for (int i = 0; i < 2; ++i) {
        const double c = r[4 * i], a = r[4 * i + 1], w = r[4 * i + 2], phi = r[4 * i + 3];
        const double arg = w * t + phi, sn = sin(arg), aw = a * w;
        ref->q[i] = c + a * sn;
        ref->dq[i] = aw * cos(arg);
        ref->ddq[i] = -((aw * w) * sn);
    }
}

/* q_r only (the stage references of the laws that need no rates) */
INLINE void reference_angles(const double *r, double t, double q[2]) {
    for (int i = 0; i < 2; ++i)
        q[i] = r[4 * i] + r[4 * i + 1] * sin(r[4 * i + 2] * t + r[4 * i + 3]);
}

/* ---- the model (generated f, M, V, G's order) ---- */
INLINE double M11_of(const params_t *p, double c2) {
    const double l1s = p->l1 * p->l1, l2s = p->l2 * p->l2;
    return ((((((THIRD * l1s) * p->m1 + l1s * p->m2) + l1s * p->mp) + (THIRD * l2s) * p->m2)
             + l2s * p->mp) + ((p->l1 * p->l2) * p->m2) * c2) + (((2. * p->l1) * p->l2) * p->mp) * c2;
}

INLINE double M12_of(const params_t *p, double c2) {
    return p->l2 * (((((THIRD * p->l2) * p->m2) + p->l2 * p->mp) + ((0.5 * p->l1) * p->m2) * c2)
                    + (p->l1 * p->mp) * c2);
}

INLINE double M22_of(const params_t *p) { return (p->l2 * p->l2) * (THIRD * p->m2 + p->mp); }

INLINE double G1_of(const params_t *p, const trig_t *t) {
    return p->g * (((((((0.5 * p->l1) * p->m1) * t->c1 + (p->l1 * p->m2) * t->c1)
                      + (p->l1 * p->mp) * t->c1) + ((0.5 * p->l2) * p->m2) * t->c12)
                    + (p->l2 * p->mp) * t->c12));
}

INLINE double G2_of(const params_t *p, const trig_t *t) {
    return ((p->g * p->l2) * (0.5 * p->m2 + p->mp)) * t->c12;
}

/* the velocity product of V1 (and of f's first row) */
INLINE double V1_core(const params_t *p, double dq1, double dq2, double s2) {
    return (((dq2 * p->l1) * p->l2) * ((((dq1 * p->m2) + (2. * dq1) * p->mp) + (0.5 * dq2) * p->m2)
                                       + dq2 * p->mp)) * s2;
}

INLINE double V2_of(const params_t *p, double dq1, double s2) {
    return ((((dq1 * dq1) * p->l1) * p->l2) * (0.5 * p->m2 + p->mp)) * s2;
}

/* f(x, tau, p): [dq; M^-1 (tau - V - G)] */
INLINE void plant(const params_t *p, const double *x, const trig_t *t, double tau1, double tau2,
                  double *dx) {
    const double dq1 = x[2], dq2 = x[3];
    const double M22 = M22_of(p), M11 = M11_of(p, t->c2), M12 = M12_of(p, t->c2);
    const double det = M11 * M22 - M12 * M12;
    const double rhs1 = (tau1 - G1_of(p, t)) + V1_core(p, dq1, dq2, t->s2);
    const double rhs2 = (tau2 - G2_of(p, t)) - V2_of(p, dq1, t->s2);
    const double a12 = M12 / det;
    dx[0] = dq1;
    dx[1] = dq2;
    dx[2] = (M22 / det) * rhs1 - a12 * rhs2;
    dx[3] = (M11 / det) * rhs2 - a12 * rhs1;
}

/* ---- the laws ---- */
INLINE double dot(const double *row, const double *v, int n) {
    double acc = row[0] * v[0];
    for (int j = 1; j < n; ++j) acc += row[j] * v[j];
    return acc;
}

INLINE void ismc_output(const loop_t *L, const double *x, const double *xi, const trig_t *t,
                        const ref_t *ref, double *u) {
    const params_t *pn = &L->pn;
    double e[2], de[2], v[2];
    for (int i = 0; i < 2; ++i) {
        e[i] = ref->q[i] - x[i];
        de[i] = ref->dq[i] - x[2 + i];
        v[i] = (ref->ddq[i] + L->a1[i] * de[i]) + L->a2[i] * e[i];
    }
    const double M11 = M11_of(pn, t->c2), M12 = M12_of(pn, t->c2), M22 = M22_of(pn);
    const double V1 = -V1_core(pn, x[2], x[3], t->s2), V2 = V2_of(pn, x[2], t->s2);
    const double ueq1 = ((M11 * v[0] + M12 * v[1]) + V1) + G1_of(pn, t);
    const double ueq2 = ((M12 * v[0] + M22 * v[1]) + V2) + G2_of(pn, t);
    for (int i = 0; i < 2; ++i) {
        const double s = ((de[i] + L->a1[i] * e[i]) + L->a2[i] * xi[i]) - xi[2 + i];
        u[i] = (i == 0 ? ueq1 : ueq2) + L->delta[i] * sign_of(s);
    }
}

/* e = x - x_r */
INLINE void oismc_error(const double *x, const ref_t *ref, double *e) {
    e[0] = x[0] - ref->q[0];
    e[1] = x[1] - ref->q[1];
    e[2] = x[2] - ref->dq[0];
    e[3] = x[3] - ref->dq[1];
}

INLINE void oismc_output(const loop_t *L, const double *x, const double *xi, const ref_t *ref,
                         double *u) {
    double e[4];
    oismc_error(x, ref, e);
    for (int i = 0; i < 2; ++i) {
        const double uo = -dot(L->K + 4 * i, e, 4);
        const double s = (dot(L->F + 4 * i, e, 4) - xi[2 + i]) - xi[i];
        u[i] = uo - L->delta[i] * sign_of(s);
    }
}

INLINE void lqrt_output(const loop_t *L, const double *x, const double *xi, double *u) {
    const double z[6] = {x[0], x[1], x[2], x[3], xi[0], xi[1]};
    u[0] = -dot(L->K, z, 6);
    u[1] = -dot(L->K + 6, z, 6);
}

/* d xi / dt of OISMC at the measured stage state y: [F (A e + B u_o); 0] */
INLINE void oismc_integrand(const loop_t *L, const double *y, const ref_t *ref, double *dxi) {
    double e[4], uo[2], rate[4];
    oismc_error(y, ref, e);
    uo[0] = -dot(L->K, e, 4);
    uo[1] = -dot(L->K + 4, e, 4);
    for (int i = 0; i < 4; ++i) rate[i] = dot(L->A + 4 * i, e, 4) + dot(L->B + 2 * i, uo, 2);
    dxi[0] = dot(L->F, rate, 4);
    dxi[1] = dot(L->F + 4, rate, 4);
}

/* ---- one step ---- */
typedef struct { double t_k, t_on_eps; double noise[4], tau_w[2]; } step_inputs_t;

/* the torque disturbance at the stage time ts (the step switches at t_k) */
INLINE double disturbance(const loop_t *L, const step_inputs_t *in, int i, double ts) {
#if WITH_DISTURBANCE
    const double *d = L->d + 4 * i;
    return (d[1] <= in->t_on_eps ? d[0] : 0) + d[2] * sin(d[3] * ts);
#else
    (void)L; (void)in; (void)i; (void)ts;
    return 0.0;
#endif
}

/* dz/dt at the stage state zs (x, xi), time ts, with u held; t_s the plant's trigonometry */
INLINE void rhs(const loop_t *L, const step_inputs_t *in, const double *zs, const trig_t *ts_trig,
                const double *u, double ts, const ref_t *ref_stage, double *dz) {
    double tau1 = u[0], tau2 = u[1];
#if WITH_DISTURBANCE
    tau1 = tau1 + disturbance(L, in, 0, ts);
    tau2 = tau2 + disturbance(L, in, 1, ts);
#endif
#if WITH_NOISE
    tau1 = tau1 + in->tau_w[0];
    tau2 = tau2 + in->tau_w[1];
#endif
    (void)in;
    plant(&L->p, zs, ts_trig, tau1, tau2, dz);
#if WITH_NOISE
    const double y[4] = {zs[0] + in->noise[0], zs[1] + in->noise[1], zs[2] + in->noise[2],
                         zs[3] + in->noise[3]};
#else
    const double *y = zs;
#endif
    if (L->law == ISMC) {
        dz[4] = ref_stage->q[0] - y[0];
        dz[5] = ref_stage->q[1] - y[1];
    } else if (L->law == LQRT) {
        dz[4] = ref_stage->q[0] - y[0];
        dz[5] = ref_stage->q[1] - y[1];
    } else {
        oismc_integrand(L, y, ref_stage, dz + 4);
    }
    (void)ts;
}

#if WITH_MEASURES
__attribute__((unused)) INLINE double out_of_bounds(const double *x, double bound) {
    double peak = fabs(x[0]), total = x[0];
    for (int i = 1; i < 4; ++i) { peak = fmax(peak, fabs(x[i])); total = total + x[i]; }
    return (!(peak <= bound) || !(fabs(total) < INFINITY)) ? 1.0 : 0.0;
}

/* the measures of sample ks (time ks dt) with state x and references q_ref */
INLINE void update_sample(acc_t *a, double ks, const double *x, const double *q_ref,
                          const double *r, const double *m, double dt) {
    const double t = ks * dt;
    const double in_tail = t >= m[0], from = t >= m[1];
    for (int i = 0; i < 2; ++i) {
        const double q = x[i], e = q_ref[i] - q, offset = r[4 * i];
#if MSE_ECI
        a->e2[i] = a->e2[i] + e * e;
#endif
#if MAX_ERROR
        a->max_error[i] = fmax(a->max_error[i], from * fabs(e));
#endif
#if STEP_CHARACTERISTICS
        const double rel = (q - a->y0[i]) / (offset - a->y0[i]);
        const double rel_max = fmax(a->rel_max[i], rel);
        a->before_lo[i] = a->before_lo[i] + (rel_max < 0.1);
        a->before_hi[i] = a->before_hi[i] + (rel_max < 0.9);
        a->after_out[i] = fmax(a->after_out[i], (fabs(rel - 1) >= 0.02) * (ks + 1));
        a->rel_max[i] = rel_max;
        a->rel_min[i] = fmin(a->rel_min[i], rel);
        a->tail_sum[i] = a->tail_sum[i] + in_tail * (offset - q);
#endif
        (void)e; (void)offset; (void)from;
    }
#if STEP_CHARACTERISTICS
    a->tail_count = a->tail_count + in_tail;
#endif
#if DIVERGENCE
    a->bad = fmax(a->bad, out_of_bounds(x, m[2]));
    a->valid = a->valid + (1 - a->bad);
#endif
    (void)a; (void)in_tail;
}

/* (count', last'): one more when the sign s is non-zero and opposite to the last one */
__attribute__((unused)) INLINE void count_change(double *count, double *last, double s) {
    *count = *count + (s * *last < 0);
    *last = s + (s == 0) * *last;
}

INLINE void update_torque(acc_t *a, double k, const double *u, const double *u_last) {
    const double later = k >= 1;
    for (int i = 0; i < 2; ++i) {
#if CHATTERING
        const double du = u[i] - u_last[i];
        count_change(&a->sign_changes[i], &a->sign_last[i], sign_of(u[i]));
        count_change(&a->reversals[i], &a->dsign_last[i], later * sign_of(du));
        a->tv[i] = a->tv[i] + later * fabs(du);
#endif
#if MSE_ECI
        a->u2[i] = a->u2[i] + u[i] * u[i];
#endif
    }
    (void)a; (void)later; (void)u; (void)u_last;
}
#endif

INLINE long run(const loop_t *L, const double *x0, const double *r, const double *m,
                const double *w, long N, double dt, double *z_end, double *x_out,
                double *u_out) {
    const int nxi = L->nxi, nz = 4 + nxi;
    const double h = dt / 2, h6 = dt / 6;
    /* z = [x (4), xi (n_xi)]; rows 4-5 are integrated, rows 6-7 (ISMC s_0, OISMC F e(0)) held */
    double z[8] = {0}, zs[8] = {0}, k1[8], k2[8], k3[8], k4[8], u[2] = {0, 0}, u_last[2] = {0, 0};
    ref_t ref0, refh, ref1;
    double k = 0;
    long steps = 0;
    for (int i = 0; i < 4; ++i) z[i] = x0[i];
    reference(r, 0.0, &ref0);
    if (L->law == OISMC) {                       /* xi = [0, F e(0)] */
        double e[4];
        oismc_error(x0, &ref0, e);
        z[6] = dot(L->F, e, 4);
        z[7] = dot(L->F + 4, e, 4);
    }
#if WITH_MEASURES
    acc_t acc;
    memset(&acc, 0, sizeof acc);
    for (int i = 0; i < 2; ++i) {
        acc.rel_max[i] = -INFINITY;
        acc.rel_min[i] = INFINITY;
        acc.y0[i] = x0[i];
    }
    update_sample(&acc, 0.0, x0, ref0.q, r, m, dt);
#else
    (void)m;
#endif
    if (x_out) for (int i = 0; i < 4; ++i) x_out[i] = z[i];
    for (; steps < N; ++steps) {
        step_inputs_t in;
        const double t = dt * k;
        in.t_k = t;
        in.t_on_eps = t + 1e-9 * dt;
#if WITH_NOISE
        for (int i = 0; i < 4; ++i) in.noise[i] = w ? w[6 * steps + i] : 0.0;
        for (int i = 0; i < 2; ++i) in.tau_w[i] = w ? w[6 * steps + 4 + i] : 0.0;
        const double y[4] = {z[0] + in.noise[0], z[1] + in.noise[1], z[2] + in.noise[2],
                             z[3] + in.noise[3]};
        const trig_t ty = trig(y[0], y[1]);
#else
        const double *y = z;
        (void)w;
#endif
        const trig_t t1 = trig(z[0], z[1]);
#if !WITH_NOISE
        const trig_t ty = t1;
#endif
        if (L->law == ISMC) ismc_output(L, y, z + 4, &ty, &ref0, u);
        else if (L->law == LQRT) lqrt_output(L, y, z + 4, u);
        else oismc_output(L, y, z + 4, &ref0, u);
        if (u_out) { u_out[2 * steps] = u[0]; u_out[2 * steps + 1] = u[1]; }

        const double th = t + h, t1s = t + dt;
        if (L->law == OISMC) { reference(r, th, &refh); reference(r, t1s, &ref1); }
        else { reference_angles(r, th, refh.q); reference_angles(r, t1s, ref1.q); }
        rhs(L, &in, z, &t1, u, t, &ref0, k1);
        for (int i = 0; i < 6; ++i) zs[i] = z[i] + h * k1[i];
        trig_t ts = trig(zs[0], zs[1]);
        rhs(L, &in, zs, &ts, u, th, &refh, k2);
        for (int i = 0; i < 6; ++i) zs[i] = z[i] + h * k2[i];
        ts = trig(zs[0], zs[1]);
        rhs(L, &in, zs, &ts, u, th, &refh, k3);
        for (int i = 0; i < 6; ++i) zs[i] = z[i] + dt * k3[i];
        ts = trig(zs[0], zs[1]);
        rhs(L, &in, zs, &ts, u, t1s, &ref1, k4);
        for (int i = 0; i < 4; ++i)
            z[i] = z[i] + h6 * (((k1[i] + 2 * k2[i]) + 2 * k3[i]) + k4[i]);
        for (int i = 4; i < 6; ++i)            /* integrated states; s_0 / F e(0) stay */
            z[i] = z[i] + h6 * (((k1[i] + 2 * k2[i]) + 2 * k3[i]) + k4[i]);
        if (x_out) for (int i = 0; i < 4; ++i) x_out[4 * (steps + 1) + i] = z[i];

        /* the reference at t_{k+1} = (k + 1) dt: the measures' now, the law's next step */
        reference(r, dt * (k + 1), &ref0);
#if WITH_MEASURES
        update_torque(&acc, k, u, u_last);
        update_sample(&acc, k + 1, z, ref0.q, r, m, dt);
#endif
        u_last[0] = u[0];
        u_last[1] = u[1];
        k = k + 1;
#if DIVERGENCE
        if (acc.bad != 0) { ++steps; break; }
#endif
    }
    z_end[0] = k;
    for (int i = 0; i < nz; ++i) z_end[1 + i] = z[i];
    z_end[1 + nz] = u_last[0];
    z_end[2 + nz] = u_last[1];
#if WITH_MEASURES
    memcpy(z_end + 3 + nz, &acc, sizeof acc);   /* acc_t is the acc block, in order */
#else
    for (int i = 0; i < N_ACC; ++i) z_end[3 + nz + i] = 0.0;
#endif
    return steps;
}

long bench_run(int law, const double *x0, const double *p, const double *pn, const double *r,
               const double *d, const double *m, const double *gains, const double *w, long N,
               double dt, double *z_end, double *x_out, double *u_out) {
    loop_t L = {0};
    if (N < 0 || !(dt > 0) || law < ISMC || law > OISMC) return -1;
    L.law = law;
    L.nxi = law == LQRT ? 2 : 4;
    L.p = read_params(p);
    L.pn = read_params(pn);
    for (int i = 0; i < 8; ++i) { L.r[i] = r[i]; L.d[i] = d ? d[i] : 0.0; }
    if (law == ISMC) {
        for (int i = 0; i < 2; ++i) {
            L.a1[i] = gains[i];
            L.a2[i] = gains[2 + i];
            L.delta[i] = gains[4 + i];
        }
    } else if (law == LQRT) {
        for (int i = 0; i < 12; ++i) L.K[i] = gains[i];
    } else {
        for (int i = 0; i < 8; ++i) { L.K[i] = gains[i]; L.F[i] = gains[8 + i]; }
        for (int i = 0; i < 16; ++i) L.A[i] = gains[16 + i];
        for (int i = 0; i < 8; ++i) L.B[i] = gains[32 + i];
        for (int i = 0; i < 2; ++i) L.delta[i] = gains[40 + i];
    }
    return run(&L, x0, L.r, m, w, N, dt, z_end, x_out, u_out);
}
