/*
 * The closed loop of an n-joint arm in MuJoCo, the law in C through its C API
 * (bench/large_arms.py; the model from bench/mujoco_arm.py).
 *
 *   mujoco_loop MODEL.mjb SPEC.bin REPEATS [OUT.bin]
 *
 * MODEL.mjb: the arm (hinge joints, constraints and contacts off, RK4 at dt) with one
 * zero-gain actuator per joint, in the armctl model's joint order, of user dynamics: its
 * activation is ISMC's integral state xi, act_dot = q_r(t) - q from mjcb_act_dyn, so that
 * MuJoCo's RK4 steps xi stage by stage with the arm.
 * SPEC.bin: doubles [n, N, dt, law, zero_start, x0 (2n), r (4n), g1 (n), g2 (n), g3 (n),
 * g4 (n), qpos address (n)] as bench/c/pinocchio_loop.cpp's, then where each armctl joint
 * sits in qpos (= its dof address for hinges).
 *
 * One step (t_k = k dt; the law as the engine's, see pinocchio_loop.cpp):
 *   mj_forward                      everything at x_k (M, bias, act_dot = e(t_k))
 *   qacc <- the law's acceleration; u = mj_rne(flg_acc = 1) = M qacc + bias (inverse dynamics)
 *   ISMC: u += delta sat(s / phi) (sign if phi = 0)
 *   qfrc_applied <- u; mj_fwdAcceleration, mj_fwdConstraint: qacc at x_k under u
 *   mj_RungeKutta(4)                the other three stages and the update, u held
 * that is one inverse dynamics and four forward dynamics per step, as the engine and the
 * Pinocchio loop. e2 += e^2 at every sample, u2 += u^2 at every step.
 *
 * One untimed run, then REPEATS timed runs (thread CPU time per step, ns, one line each);
 * then "e2 ..." and "u2 ..." of the last run. OUT.bin, if given, receives the last run's q
 * ((N+1) x n) and u (N x n), doubles, row-major, in the armctl joint order.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <mujoco/mujoco.h>

#define MAXN 16

typedef struct {
    int n, law, zero_start;
    long N;
    double dt;
    double x0[2 * MAXN], c[MAXN], a[MAXN], w[MAXN], ph[MAXN];
    double g1[MAXN], g2[MAXN], g3[MAXN], g4[MAXN];
    int adr[MAXN];
} spec_t;

static spec_t S;

static double thread_ns(void) {
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return 1e9 * ts.tv_sec + ts.tv_nsec;
}

/* ISMC's dxi_i/dt = q_r,i(t) - q_i at the stage's time and state; 0 for computed torque */
static mjtNum integrand(const mjModel *m, const mjData *d, int id) {
    (void)m;
    if (S.law != 0) return 0;
    return S.c[id] + S.a[id] * sin(S.w[id] * d->time + S.ph[id]) - d->qpos[S.adr[id]];
}

static void run(const mjModel *m, mjData *d, double *e2, double *u2, double *q_out,
                double *u_out) {
    const int n = S.n;
    double s0[MAXN] = {0}, u[MAXN], full[MAXN * 4];
    mj_resetData(m, d);
    for (int i = 0; i < n; ++i) {
        d->qpos[S.adr[i]] = S.x0[i];
        d->qvel[S.adr[i]] = S.x0[n + i];
        e2[i] = u2[i] = 0;
    }
    for (int i = 0; i < n; ++i) {
        const double sn = sin(S.ph[i]), e = S.c[i] + S.a[i] * sn - S.x0[i];
        const double de = S.a[i] * S.w[i] * cos(S.ph[i]) - S.x0[n + i];
        if (S.law == 0 && S.zero_start) s0[i] = de + S.g1[i] * e;
        e2[i] += e * e;
        if (q_out) q_out[i] = S.x0[i];
    }
    for (long k = 0; k < S.N; ++k) {
        const double t = k * S.dt;
        d->time = t;
        mj_forward(m, d);
        double sw[MAXN];
        for (int i = 0; i < n; ++i) {
            const double arg = S.w[i] * t + S.ph[i], sn = sin(arg), aw = S.a[i] * S.w[i];
            const double e = S.c[i] + S.a[i] * sn - d->qpos[S.adr[i]];
            const double de = aw * cos(arg) - d->qvel[S.adr[i]], ddqr = -aw * S.w[i] * sn;
            if (S.law == 0) {
                d->qacc[S.adr[i]] = ddqr + S.g1[i] * de + S.g2[i] * e;
                const double s = de + S.g1[i] * e + S.g2[i] * d->act[i] - s0[i];
                sw[i] = S.g4[i] > 0 ? fmin(fmax(s / S.g4[i], -1.0), 1.0) : (s > 0) - (s < 0);
            } else {
                d->qacc[S.adr[i]] = ddqr + S.g2[i] * de + S.g1[i] * e;
                sw[i] = 0;
            }
        }
        mj_rne(m, d, 1, full);
        for (int i = 0; i < n; ++i) {
            u[i] = full[S.adr[i]] + (S.law == 0 ? S.g3[i] * sw[i] : 0.0);
            d->qfrc_applied[S.adr[i]] = u[i];
            u2[i] += u[i] * u[i];
            if (u_out) u_out[k * n + i] = u[i];
        }
        mj_fwdAcceleration(m, d);
        mj_fwdConstraint(m, d);
        mj_RungeKutta(m, d, 4);
        const double t1 = (k + 1) * S.dt;
        for (int i = 0; i < n; ++i) {
            const double e = S.c[i] + S.a[i] * sin(S.w[i] * t1 + S.ph[i]) - d->qpos[S.adr[i]];
            e2[i] += e * e;
            if (q_out) q_out[(k + 1) * n + i] = d->qpos[S.adr[i]];
        }
    }
}

int main(int argc, char **argv) {
    if (argc != 4 && argc != 5) {
        fprintf(stderr, "usage: mujoco_loop MODEL.mjb SPEC.bin REPEATS [OUT.bin]\n");
        return 2;
    }
    mjModel *m = mj_loadModel(argv[1], NULL);
    if (!m) { fprintf(stderr, "cannot load %s\n", argv[1]); return 2; }
    double raw[5 + 11 * MAXN];
    FILE *fp = fopen(argv[2], "rb");
    if (!fp) { fprintf(stderr, "cannot read %s\n", argv[2]); return 2; }
    const size_t got = fread(raw, sizeof(double), sizeof raw / sizeof(double), fp);
    fclose(fp);
    S.n = got >= 5 ? (int)raw[0] : 0;
    if (got < 5 || S.n < 1 || S.n > MAXN || got != (size_t)(5 + 11 * S.n) || m->nv != S.n
        || m->nq != S.n || m->na != S.n || m->nu != S.n) {
        fprintf(stderr, "SPEC holds %zu numbers for n = %d (model nq %ld, nv %ld, na %ld)\n",
                got, S.n, (long)m->nq, (long)m->nv, (long)m->na);
        return 2;
    }
    const int n = S.n;
    S.N = (long)raw[1];
    S.dt = raw[2];
    S.law = (int)raw[3];
    S.zero_start = raw[4] != 0;
    if ((S.law != 0 && S.law != 1) || fabs(m->opt.timestep - S.dt) > 1e-15 * S.dt
        || m->opt.integrator != mjINT_RK4) {
        fprintf(stderr, "law %d, or the model's step %g / integrator %d is not RK4 at %g\n",
                S.law, m->opt.timestep, m->opt.integrator, S.dt);
        return 2;
    }
    const double *p = raw + 5;
    for (int i = 0; i < 2 * n; ++i) S.x0[i] = *p++;
    for (int i = 0; i < n; ++i, p += 4) {
        S.c[i] = p[0]; S.a[i] = p[1]; S.w[i] = p[2]; S.ph[i] = p[3];
    }
    for (int i = 0; i < n; ++i) S.g1[i] = *p++;
    for (int i = 0; i < n; ++i) S.g2[i] = *p++;
    for (int i = 0; i < n; ++i) S.g3[i] = *p++;
    for (int i = 0; i < n; ++i) S.g4[i] = *p++;
    for (int i = 0; i < n; ++i) S.adr[i] = (int)*p++;
    mjcb_act_dyn = integrand;
    mjData *d = mj_makeData(m);
    const long repeats = atol(argv[3]);
    double e2[MAXN], u2[MAXN];
    run(m, d, e2, u2, NULL, NULL);   /* warm */
    for (long r = 0; r < repeats; ++r) {
        const double t0 = thread_ns();
        run(m, d, e2, u2, NULL, NULL);
        printf("%.3f\n", (thread_ns() - t0) / S.N);
    }
    if (argc == 5) {
        double *q_out = malloc(sizeof(double) * (S.N + 1) * n);
        double *u_out = malloc(sizeof(double) * S.N * n);
        run(m, d, e2, u2, q_out, u_out);
        FILE *out = fopen(argv[4], "wb");
        if (!out || fwrite(q_out, sizeof(double), (S.N + 1) * n, out) != (size_t)((S.N + 1) * n)
            || fwrite(u_out, sizeof(double), S.N * n, out) != (size_t)(S.N * n)) {
            fprintf(stderr, "cannot write %s\n", argv[4]);
            return 2;
        }
        fclose(out);
        free(q_out);
        free(u_out);
    }
    printf("e2");
    for (int i = 0; i < n; ++i) printf(" %.17g", e2[i]);
    printf("\nu2");
    for (int i = 0; i < n; ++i) printf(" %.17g", u2[i]);
    printf("\n");
    mj_deleteData(d);
    mj_deleteModel(m);
    return 0;
}
