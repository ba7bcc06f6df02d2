/*
 * The leanest hand-written closed loop of the 2-link arm: one loop per law of the paper.
 *
 * Written for speed, as an engineer who knows this arm would write it, not in the engine's
 * operation order (bench/c/closed_loop.c is that one): the arm's parameters folded into five
 * constants once, M^-1 in closed form by its determinant, one sincos per joint angle per
 * RK4 stage shared by the plant and (at the first stage) the law, cos(q1 + q2) from them,
 * the reference's sincos once per stage time (t_{k+1} reused as the next step's t_k),
 * OISMC's integrand folded into one 2x4 matrix. The results equal the engine's to rounding
 * (and, for the switching laws, to the switches rounding moves), not bit for bit;
 * bench/lean_c.py states the tolerance it checks.
 *
 * The closed loop (t_k = k dt, zero-order hold of u over the step, classical RK4):
 *
 *     u_k      = law(x_k, xi_k, ref(t_k))
 *     [x; xi] <- RK4 over [t_k, t_k + dt] of  dx/dt = f(x, u_k),  dxi/dt = integrand
 *     e2      += (q_r(t_k) - q_k)^2 at every sample k = 0..N,   u2 += u_k^2 at every step
 *
 * so that MSE = e2 / (N + 1) (rad^2) and ECI = u2 dt (N^2 m^2 s), per link, as the engine's.
 *
 * The arm (uniform rods m_i, l_i, a point payload mp at the tip, gravity g; q1 from the
 * horizontal, q2 relative): with c_i = cos q_i, s_2 = sin q_2, c_12 = cos(q1 + q2),
 *
 *     b = (m2/3 + mp) l2^2,   a = (m1/3 + m2 + mp) l1^2 + b,   h = (m2/2 + mp) l1 l2,
 *     g1 = g (m1/2 + m2 + mp) l1,   g2 = g (m2/2 + mp) l2,
 *     M = [[a + 2 h c2, b + h c2], [b + h c2, b]],
 *     V = [-h s2 dq2 (2 dq1 + dq2), h s2 dq1^2],   G = [g1 c1 + g2 c12, g2 c12],
 *     ddq = M^-1 (tau - V - G).
 *
 * The laws (e = q_r - q, sign(0) = 0):
 *     ISMC   u = M (ddq_r + a1 de + a2 e) + V + G + delta sign(de + a1 e + a2 xi),
 *            dxi/dt = e                                        (s_0 = 0: the paper's reading)
 *     LQRT   u = -K [q; dq; xi],  dxi/dt = e                   (K 2x6)
 *     OISMC  e_o = x - x_r, u = -K e_o - delta sign(F e_o - F e_o(0) - xi),
 *            dxi/dt = P e_o with P = F (A - B K) (2x4)         (K, F 2x4, A 4x4, B 4x2)
 *
 * lean_run_measured is the same loop with every measure the engine keeps instead of the two
 * sums (sim/engine/online_metrics.py: MSE and ECI, step characteristics, chattering, the
 * largest error after max_error_from, the divergence test, which stops a run at the step it
 * diverges), written as plainly: per sample a few compares and sums per link.
 *
 * Exported (returns the steps taken, N unless the run diverged; -1 for a bad argument):
 *   long lean_run(int law, const double *x0, const double *p, const double *pn,
 *                 const double *r, const double *gains, long N, double dt,
 *                 double *out, double *x_out, double *u_out)
 *   long lean_run_measured(int law, const double *x0, const double *p, const double *pn,
 *                          const double *r, const double *gains, const double *m, long N,
 *                          double dt, double *acc_out)
 * law 0 ISMC (gains [a1 (2), a2 (2), delta (2)]), 1 LQRT (K 2x6), 2 OISMC ([K (2x4), F (2x4),
 * A (4x4), B (4x2), delta (2)]), row-major; p, pn the plant's and the law's parameters
 * [m1, m2, l1, l2, mp, g]; r = [offset, amplitude, omega, phase] per link (q_r = c + a
 * sin(w t + phi)); out = [e2 (2), u2 (2), x_N (4), xi_N (2)]; x_out ((N+1) x 4) and
 * u_out (N x 2) may be NULL; m = [tail_start, max_error_from, bound] (s, s, state units);
 * acc_out receives the engine's 33 accumulators in its order (acc_t below), which the
 * engine's finalize() turns into the run's measures.
 */
#define _GNU_SOURCE
#include <math.h>
#include <stddef.h>
#include <string.h>

#define INLINE static inline __attribute__((always_inline))

typedef struct { double a, b, h, g1, g2; } arm_t;
typedef struct { double c1, s1, c2, s2, c12; } trig_t;
/* q_r, dq_r, ddq_r of both links at one instant */
typedef struct { double q[2], dq[2], ddq[2]; } ref_t;
typedef struct { double c[2], a[2], w[2], phi[2], aw[2], aww[2]; } refp_t;

INLINE arm_t arm_of(const double *p) {
    const double m1 = p[0], m2 = p[1], l1 = p[2], l2 = p[3], mp = p[4], g = p[5];
    arm_t A;
    A.b = (m2 / 3 + mp) * l2 * l2;
    A.a = (m1 / 3 + m2 + mp) * l1 * l1 + A.b;
    A.h = (m2 / 2 + mp) * l1 * l2;
    A.g1 = g * (m1 / 2 + m2 + mp) * l1;
    A.g2 = g * (m2 / 2 + mp) * l2;
    return A;
}

INLINE trig_t trig(double q1, double q2) {
    trig_t t;
    sincos(q1, &t.s1, &t.c1);
    sincos(q2, &t.s2, &t.c2);
    t.c12 = t.c1 * t.c2 - t.s1 * t.s2;
    return t;
}

INLINE refp_t refp_of(const double *r) {
    refp_t R;
    for (int i = 0; i < 2; ++i) {
        R.c[i] = r[4 * i]; R.a[i] = r[4 * i + 1]; R.w[i] = r[4 * i + 2]; R.phi[i] = r[4 * i + 3];
        R.aw[i] = R.a[i] * R.w[i];
        R.aww[i] = R.aw[i] * R.w[i];
    }
    return R;
}

INLINE void reference(const refp_t *R, double t, ref_t *ref) {
    for (int i = 0; i < 2; ++i) {
        double s, c;
        sincos(R->w[i] * t + R->phi[i], &s, &c);
        ref->q[i] = R->c[i] + R->a[i] * s;
        ref->dq[i] = R->aw[i] * c;
        ref->ddq[i] = -R->aww[i] * s;
    }
}

INLINE void reference_q(const refp_t *R, double t, double q[2]) {
    for (int i = 0; i < 2; ++i) q[i] = R->c[i] + R->a[i] * sin(R->w[i] * t + R->phi[i]);
}

INLINE double sgn(double s) { return (s > 0) - (s < 0); }

/* ddq = M^-1 (tau - V - G) */
INLINE void accel(const arm_t *A, const trig_t *t, double dq1, double dq2, double tau1,
                  double tau2, double *ddq1, double *ddq2) {
    const double hs = A->h * t->s2, G2 = A->g2 * t->c12;
    const double M11 = A->a + 2 * A->h * t->c2, M12 = A->b + A->h * t->c2, M22 = A->b;
    const double r1 = tau1 + hs * dq2 * (2 * dq1 + dq2) - (A->g1 * t->c1 + G2);
    const double r2 = tau2 - hs * dq1 * dq1 - G2;
    const double idet = 1.0 / (M11 * M22 - M12 * M12);
    *ddq1 = (M22 * r1 - M12 * r2) * idet;
    *ddq2 = (M11 * r2 - M12 * r1) * idet;
}

/* u = M v + V + G */
INLINE void inverse_dynamics(const arm_t *A, const trig_t *t, double dq1, double dq2, double v1,
                             double v2, double *u1, double *u2) {
    const double hs = A->h * t->s2, G2 = A->g2 * t->c12;
    const double M12 = A->b + A->h * t->c2;
    *u1 = (A->a + 2 * A->h * t->c2) * v1 + M12 * v2 - hs * dq2 * (2 * dq1 + dq2)
          + A->g1 * t->c1 + G2;
    *u2 = M12 * v1 + A->b * v2 + hs * dq1 * dq1 + G2;
}

/* the engine's accumulators (sim/engine/online_metrics.py), in its order */
typedef struct {
    double e2[2], u2[2], tv[2], sign_changes[2], sign_last[2], reversals[2], dsign_last[2],
        max_error[2], before_lo[2], before_hi[2], after_out[2], rel_max[2], rel_min[2],
        tail_sum[2], y0[2], tail_count, bad, valid;
} acc_t;
#define N_ACC 33
_Static_assert(sizeof(acc_t) == N_ACC * sizeof(double), "acc_t is the engine's acc block");

INLINE double sign_of(double s) { return s < 0 ? -1.0 : (s > 0 ? 1.0 : s); }

/* sample ks (time ks dt): state z, references q_r; m = [tail_start, max_error_from, bound] */
INLINE void measure_sample(acc_t *a, double ks, const double *z, const double *q_r,
                           const refp_t *R, const double *m, double dt) {
    const double t = ks * dt, in_tail = t >= m[0], from = t >= m[1];
    for (int i = 0; i < 2; ++i) {
        const double q = z[i], e = q_r[i] - q, offset = R->c[i];
        a->e2[i] += e * e;
        a->max_error[i] = fmax(a->max_error[i], from * fabs(e));
        const double rel = (q - a->y0[i]) / (offset - a->y0[i]);
        const double rel_max = fmax(a->rel_max[i], rel);
        a->before_lo[i] += rel_max < 0.1;
        a->before_hi[i] += rel_max < 0.9;
        a->after_out[i] = fmax(a->after_out[i], (fabs(rel - 1) >= 0.02) * (ks + 1));
        a->rel_max[i] = rel_max;
        a->rel_min[i] = fmin(a->rel_min[i], rel);
        a->tail_sum[i] += in_tail * (offset - q);
    }
    a->tail_count += in_tail;
    double peak = fabs(z[0]), total = z[0];
    for (int i = 1; i < 4; ++i) { peak = fmax(peak, fabs(z[i])); total += z[i]; }
    a->bad = fmax(a->bad, (!(peak <= m[2]) || !(fabs(total) < INFINITY)) ? 1.0 : 0.0);
    a->valid += 1 - a->bad;
}

/* one more change when the sign s is non-zero and opposite to the last non-zero one */
INLINE void count_change(double *count, double *last, double s) {
    *count += s * *last < 0;
    *last = s + (s == 0) * *last;
}

/* the torque u_k of step k, u_last = u_{k-1} */
INLINE void measure_torque(acc_t *a, double k, const double *u, const double *u_last) {
    const double later = k >= 1;
    for (int i = 0; i < 2; ++i) {
        const double du = u[i] - u_last[i];
        count_change(&a->sign_changes[i], &a->sign_last[i], sign_of(u[i]));
        count_change(&a->reversals[i], &a->dsign_last[i], later * sign_of(du));
        a->tv[i] += later * fabs(du);
        a->u2[i] += u[i] * u[i];
    }
}

typedef struct {
    arm_t P, L;                      /* plant, law */
    refp_t R;
    double a1[2], a2[2], delta[2];   /* ISMC; delta also OISMC */
    double K[12], F[8], Pm[8];       /* LQRT K 2x6; OISMC K 2x4, F 2x4, P = F (A - B K) */
    double s0[2];                    /* OISMC F e_o(0) */
} loop_t;

/* dz/dt of z = [q1, q2, dq1, dq2, xi1, xi2] with u held; t the stage's trigonometry */
INLINE void deriv(const int lw, const loop_t *L, const double *z, const trig_t *t,
                  const double *u, const ref_t *ref, double *dz) {
    dz[0] = z[2];
    dz[1] = z[3];
    accel(&L->P, t, z[2], z[3], u[0], u[1], dz + 2, dz + 3);
    if (lw == 2) {
        const double e[4] = {z[0] - ref->q[0], z[1] - ref->q[1], z[2] - ref->dq[0],
                             z[3] - ref->dq[1]};
        for (int i = 0; i < 2; ++i) {
            const double *P = L->Pm + 4 * i;
            dz[4 + i] = P[0] * e[0] + P[1] * e[1] + P[2] * e[2] + P[3] * e[3];
        }
    } else {
        dz[4] = ref->q[0] - z[0];
        dz[5] = ref->q[1] - z[1];
    }
}

INLINE void law(const int lw, const loop_t *L, const double *z, const trig_t *t,
                const ref_t *ref, double *u) {
    if (lw == 0) {
        double v[2], s[2];
        for (int i = 0; i < 2; ++i) {
            const double e = ref->q[i] - z[i], de = ref->dq[i] - z[2 + i];
            v[i] = ref->ddq[i] + L->a1[i] * de + L->a2[i] * e;
            s[i] = de + L->a1[i] * e + L->a2[i] * z[4 + i];
        }
        inverse_dynamics(&L->L, t, z[2], z[3], v[0], v[1], u, u + 1);
        u[0] += L->delta[0] * sgn(s[0]);
        u[1] += L->delta[1] * sgn(s[1]);
    } else if (lw == 1) {
        for (int i = 0; i < 2; ++i) {
            const double *K = L->K + 6 * i;
            u[i] = -(K[0] * z[0] + K[1] * z[1] + K[2] * z[2] + K[3] * z[3] + K[4] * z[4]
                     + K[5] * z[5]);
        }
    } else {
        const double e[4] = {z[0] - ref->q[0], z[1] - ref->q[1], z[2] - ref->dq[0],
                             z[3] - ref->dq[1]};
        for (int i = 0; i < 2; ++i) {
            const double *K = L->K + 4 * i, *F = L->F + 4 * i;
            const double uo = -(K[0] * e[0] + K[1] * e[1] + K[2] * e[2] + K[3] * e[3]);
            const double s = F[0] * e[0] + F[1] * e[1] + F[2] * e[2] + F[3] * e[3] - L->s0[i]
                             - z[4 + i];
            u[i] = uo - L->delta[i] * sgn(s);
        }
    }
}

/* the stage reference: the angles only, except for OISMC (its error has the rates) */
INLINE void stage_reference(const int lw, const loop_t *L, double t, ref_t *ref) {
    if (lw == 2) reference(&L->R, t, ref);
    else reference_q(&L->R, t, ref->q);
}

/* measured = 0: the sums e2, u2 into out; 1: every measure into acc (m its settings) */
INLINE long run(const int lw, const int measured, const loop_t *L, const double *x0, long N,
                double dt, const double *m, double *out, double *acc_out, double *x_out,
                double *u_out) {
    const double h = 0.5 * dt, h6 = dt / 6;
    double z[6] = {x0[0], x0[1], x0[2], x0[3], 0, 0}, zs[6], k1[6], k2[6], k3[6], k4[6], u[2];
    double e2[2], u2[2] = {0, 0}, u_last[2] = {0, 0};
    ref_t r0, rh, r1;
    acc_t acc;
    long k = 0;
    reference(&L->R, 0.0, &r0);
    if (measured) {
        memset(&acc, 0, sizeof acc);
        for (int i = 0; i < 2; ++i) {
            acc.rel_max[i] = -INFINITY;
            acc.rel_min[i] = INFINITY;
            acc.y0[i] = x0[i];
        }
        measure_sample(&acc, 0.0, z, r0.q, &L->R, m, dt);
    } else {
        e2[0] = (r0.q[0] - z[0]) * (r0.q[0] - z[0]);
        e2[1] = (r0.q[1] - z[1]) * (r0.q[1] - z[1]);
    }
    if (x_out) for (int i = 0; i < 4; ++i) x_out[i] = z[i];
    for (; k < N; ++k) {
        const double t = k * dt;
        const trig_t t0 = trig(z[0], z[1]);
        law(lw, L, z, &t0, &r0, u);
        if (u_out) { u_out[2 * k] = u[0]; u_out[2 * k + 1] = u[1]; }
        if (measured) {
            measure_torque(&acc, (double)k, u, u_last);
            u_last[0] = u[0];
            u_last[1] = u[1];
        } else {
            u2[0] += u[0] * u[0];
            u2[1] += u[1] * u[1];
        }
        stage_reference(lw, L, t + h, &rh);
        reference(&L->R, t + dt, &r1);      /* the last stage's, the measure's, the next law's */
        deriv(lw, L, z, &t0, u, &r0, k1);
        for (int i = 0; i < 6; ++i) zs[i] = z[i] + h * k1[i];
        trig_t ts = trig(zs[0], zs[1]);
        deriv(lw, L, zs, &ts, u, &rh, k2);
        for (int i = 0; i < 6; ++i) zs[i] = z[i] + h * k2[i];
        ts = trig(zs[0], zs[1]);
        deriv(lw, L, zs, &ts, u, &rh, k3);
        for (int i = 0; i < 6; ++i) zs[i] = z[i] + dt * k3[i];
        ts = trig(zs[0], zs[1]);
        deriv(lw, L, zs, &ts, u, &r1, k4);
        for (int i = 0; i < 6; ++i) z[i] += h6 * (k1[i] + 2 * (k2[i] + k3[i]) + k4[i]);
        if (x_out) for (int i = 0; i < 4; ++i) x_out[4 * (k + 1) + i] = z[i];
        r0 = r1;
        if (measured) {
            measure_sample(&acc, (double)(k + 1), z, r1.q, &L->R, m, dt);
            if (acc.bad != 0) { ++k; break; }
        } else {
            const double d1 = r1.q[0] - z[0], d2 = r1.q[1] - z[1];
            e2[0] += d1 * d1;
            e2[1] += d2 * d2;
        }
    }
    if (measured) {
        memcpy(acc_out, &acc, sizeof acc);
    } else {
        out[0] = e2[0]; out[1] = e2[1]; out[2] = u2[0]; out[3] = u2[1];
        for (int i = 0; i < 6; ++i) out[4 + i] = z[i];
    }
    return k;
}

/* the loop's constants from the arguments of lean_run; 0, or -1 for a bad argument */
static int setup(loop_t *Lp, int law, const double *x0, const double *p, const double *pn,
                 const double *r, const double *gains, long N, double dt) {
    loop_t L = {0};
    if (N < 0 || !(dt > 0) || law < 0 || law > 2) return -1;
    L.P = arm_of(p);
    L.L = arm_of(pn);
    L.R = refp_of(r);
    if (law == 0) {
        for (int i = 0; i < 2; ++i) {
            L.a1[i] = gains[i]; L.a2[i] = gains[2 + i]; L.delta[i] = gains[4 + i];
        }
    } else if (law == 1) {
        for (int i = 0; i < 12; ++i) L.K[i] = gains[i];
    } else {
        const double *K = gains, *F = gains + 8, *A = gains + 16, *B = gains + 32;
        double AmBK[16];
        for (int i = 0; i < 8; ++i) { L.K[i] = K[i]; L.F[i] = F[i]; }
        for (int i = 0; i < 4; ++i)
            for (int j = 0; j < 4; ++j)
                AmBK[4 * i + j] = A[4 * i + j] - (B[2 * i] * K[j] + B[2 * i + 1] * K[4 + j]);
        for (int i = 0; i < 2; ++i) {
            for (int j = 0; j < 4; ++j) {
                double acc = 0;
                for (int l = 0; l < 4; ++l) acc += F[4 * i + l] * AmBK[4 * l + j];
                L.Pm[4 * i + j] = acc;
            }
            L.delta[i] = gains[40 + i];
        }
        ref_t r0;
        reference(&L.R, 0.0, &r0);
        const double e[4] = {x0[0] - r0.q[0], x0[1] - r0.q[1], x0[2] - r0.dq[0], x0[3] - r0.dq[1]};
        for (int i = 0; i < 2; ++i)
            L.s0[i] = F[4 * i] * e[0] + F[4 * i + 1] * e[1] + F[4 * i + 2] * e[2]
                      + F[4 * i + 3] * e[3];
    }
    *Lp = L;
    return 0;
}

/* one loop per law and flavour: each is compiled with its branches folded */
long lean_run(int law, const double *x0, const double *p, const double *pn, const double *r,
              const double *gains, long N, double dt, double *out, double *x_out,
              double *u_out) {
    loop_t L;
    if (setup(&L, law, x0, p, pn, r, gains, N, dt) < 0) return -1;
    switch (law) {
    case 0: return run(0, 0, &L, x0, N, dt, NULL, out, NULL, x_out, u_out);
    case 1: return run(1, 0, &L, x0, N, dt, NULL, out, NULL, x_out, u_out);
    default: return run(2, 0, &L, x0, N, dt, NULL, out, NULL, x_out, u_out);
    }
}

long lean_run_measured(int law, const double *x0, const double *p, const double *pn,
                       const double *r, const double *gains, const double *m, long N,
                       double dt, double *acc_out) {
    loop_t L;
    if (setup(&L, law, x0, p, pn, r, gains, N, dt) < 0) return -1;
    switch (law) {
    case 0: return run(0, 1, &L, x0, N, dt, m, NULL, acc_out, NULL, NULL);
    case 1: return run(1, 1, &L, x0, N, dt, m, NULL, acc_out, NULL, NULL);
    default: return run(2, 1, &L, x0, N, dt, m, NULL, acc_out, NULL, NULL);
    }
}
