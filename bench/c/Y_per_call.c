/* Time a generated model's regressor Y(q, dq, ddq, p) per call (with the model's C source).
 *
 *   Y_per_call STATES.bin COUNT N NP ROUNDS CALLS
 *
 * STATES.bin holds COUNT records of [q (N), dq (N), ddq (N)] doubles; p is read after them
 * (NP). Each round calls Y CALLS times, cycling through the states, and prints ns per call;
 * the sum of one output entry per call is printed last so that nothing is optimised away. */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

typedef double casadi_real;
typedef long long int casadi_int;
int Y(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
int Y_work(casadi_int* sz_arg, casadi_int* sz_res, casadi_int* sz_iw, casadi_int* sz_w);

static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

int main(int argc, char** argv) {
  if (argc != 7) { fprintf(stderr, "usage: Y_per_call STATES COUNT N NP ROUNDS CALLS\n"); return 2; }
  long count = atol(argv[2]), n = atol(argv[3]), np_ = atol(argv[4]);
  long rounds = atol(argv[5]), calls = atol(argv[6]);
  long rec = 3 * n;
  double* data = malloc(sizeof(double) * (count * rec + np_));
  FILE* fp = fopen(argv[1], "rb");
  if (!fp || fread(data, sizeof(double), count * rec + np_, fp) != (size_t)(count * rec + np_)) {
    fprintf(stderr, "cannot read %s\n", argv[1]); return 2;
  }
  fclose(fp);
  const double* p = data + count * rec;
  casadi_int sz_arg, sz_res, sz_iw, sz_w;
  Y_work(&sz_arg, &sz_res, &sz_iw, &sz_w);
  const casadi_real** arg = malloc(sizeof(casadi_real*) * (sz_arg > 4 ? sz_arg : 4));
  casadi_real** res = malloc(sizeof(casadi_real*) * (sz_res > 1 ? sz_res : 1));
  casadi_int* iw = malloc(sizeof(casadi_int) * (sz_iw + 1));
  casadi_real* w = malloc(sizeof(casadi_real) * (sz_w + 1));
  double* out = malloc(sizeof(double) * 13 * n * n);
  double checksum = 0;
  for (long r = 0; r < rounds; ++r) {
    double t0 = now();
    for (long k = 0; k < calls; ++k) {
      const double* s = data + (k % count) * rec;
      arg[0] = s; arg[1] = s + n; arg[2] = s + 2 * n; arg[3] = p; res[0] = out;
      Y(arg, res, iw, w, 0);
      checksum += out[n * n];
    }
    printf("%.3f\n", 1e9 * (now() - t0) / calls);
  }
  printf("checksum %.17g\n", checksum);
  return 0;
}
