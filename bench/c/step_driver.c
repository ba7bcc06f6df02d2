/*
 * Diagnostic driver: the engine's own CasADi step function, called in a plain C loop.
 *
 * The benchmark generates the engine's step(z, p, r, d) -> (z_next, u) with
 * CasADi's code generator (sim.engine.build_step, renamed bench_engine_step)
 * and compiles it together with this file. The loop writes z (N+1) x nz and
 * u N x 2 straight into the caller's buffers, so its time separates the
 * step's own arithmetic from the engine's horizon function (mapaccum blocks
 * and the copies between them).
 *
 * Build: gcc -O3 -shared -fPIC step.c step_driver.c -o step.so -lm
 */
#include <stdlib.h>

typedef double casadi_real;
typedef long long int casadi_int;

int bench_engine_step(const casadi_real **arg, casadi_real **res, casadi_int *iw,
                      casadi_real *w, int mem);

/* sz_* are the step function's work sizes (casadi Function.sz_arg() etc.). */
int bench_step_loop(const double *z0, int nz, const double *p, const double *r,
                    const double *d, long N, double *z_out, double *u_out, int sz_arg,
                    int sz_res, int sz_iw, int sz_w) {
    const casadi_real **arg = calloc(sz_arg > 4 ? sz_arg : 4, sizeof *arg);
    casadi_real **res = calloc(sz_res > 2 ? sz_res : 2, sizeof *res);
    casadi_int *iw = calloc(sz_iw > 1 ? sz_iw : 1, sizeof *iw);
    casadi_real *w = calloc(sz_w > 1 ? sz_w : 1, sizeof *w);
    int rc = (arg && res && iw && w) ? 0 : 2;
    for (int i = 0; i < nz && !rc; ++i) z_out[i] = z0[i];
    for (long k = 0; k < N && !rc; ++k) {
        arg[0] = z_out + nz * k;
        arg[1] = p;
        arg[2] = r;
        arg[3] = d;
        res[0] = z_out + nz * (k + 1);
        res[1] = u_out + 2 * k;
        rc = bench_engine_step(arg, res, iw, w, 0);
    }
    free(arg);
    free(res);
    free(iw);
    free(w);
    return rc;
}
