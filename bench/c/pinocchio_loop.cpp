// The closed loop of an n-joint arm, hand-written in C++ around Pinocchio (bench/large_arms.py).
//
//   pinocchio_loop MODEL.bin SPEC.bin SOLVER REPEATS [OUT.bin]
//
// MODEL.bin: a pinocchio::Model saved with saveToBinary (nq = nv = n, revolute joints).
// SPEC.bin: doubles [n, N, dt, law, zero_start, x0 (2n), r (4n), g1 (n), g2 (n), g3 (n), g4 (n)]
// with law 0 ISMC (g = alpha1, alpha2, delta, phi; phi = 0: sign(s)) or 1 computed torque
// (g = kp, kd, unused, unused); r = [offset, amplitude, omega, phase] per joint.
// SOLVER: "aba" (ddq = aba(q, dq, tau)) or "crba" (M = crba(q), b = nonLinearEffects(q, dq),
// ddq from Pinocchio's sparse Cholesky of M: cholesky::decompose, cholesky::solve).
//
// The loop (t_k = k dt, u held over the step, classical RK4), as the engine's:
//   q_r = c + a sin(w t + phi), e = q_r - q, de = dq_r - dq,
//   ISMC   s = de + alpha1 e + alpha2 xi - s_0  (s_0 = s(0) if zero_start, else 0),
//          u = rnea(q, dq, ddq_r + alpha1 de + alpha2 e) + delta sat(s / phi)  (sign if phi 0),
//          dxi/dt = e
//   CT     u = rnea(q, dq, ddq_r + kd de + kp e)
//   e2 += e^2 at every sample k = 0..N, u2 += u^2 at every step (MSE's and ECI's sums).
// rnea(q, dq, a) = M(q) a + C(q, dq) dq + g(q): the law's inverse dynamics in one pass.
//
// One untimed run, then REPEATS timed runs: each prints its thread CPU time per step (ns);
// then "e2 ..." and "u2 ..." (n each) of the last run. OUT.bin, if given, receives the last
// run's q ((N+1) x n) then u (N x n), doubles, row-major.
#include <time.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/cholesky.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/serialization.hpp>

using Eigen::VectorXd;

namespace {

double thread_ns() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e9 * ts.tv_sec + ts.tv_nsec;
}

struct Spec {
  int n = 0, law = 0;
  long N = 0;
  double dt = 0;
  bool zero_start = false;
  VectorXd x0, c, a, w, phase, g1, g2, g3, g4;
};

struct Loop {
  const pinocchio::Model& model;
  pinocchio::Data data;
  const Spec& sp;
  bool crba;
  VectorXd qr, dqr, ddqr;

  Loop(const pinocchio::Model& m, const Spec& s, bool use_crba)
      : model(m), data(m), sp(s), crba(use_crba), qr(s.n), dqr(s.n), ddqr(s.n) {}

  void reference(double t, bool rates) {
    for (int i = 0; i < sp.n; ++i) {
      const double arg = sp.w[i] * t + sp.phase[i], sn = std::sin(arg);
      qr[i] = sp.c[i] + sp.a[i] * sn;
      if (rates) {
        dqr[i] = sp.a[i] * sp.w[i] * std::cos(arg);
        ddqr[i] = -sp.a[i] * sp.w[i] * sp.w[i] * sn;
      }
    }
  }

  // ddq of the plant, into out
  void accel(const VectorXd& q, const VectorXd& v, const VectorXd& tau, VectorXd& out) {
    if (crba) {
      pinocchio::crba(model, data, q);
      pinocchio::nonLinearEffects(model, data, q, v);
      out = tau - data.nle;
      pinocchio::cholesky::decompose(model, data);
      pinocchio::cholesky::solve(model, data, out);
    } else {
      out = pinocchio::aba(model, data, q, v, tau);
    }
  }

  // one run; returns the e2, u2 sums; q_out, u_out (may be null) the trajectory
  void run(VectorXd& e2, VectorXd& u2, double* q_out, double* u_out) {
    const int n = sp.n;
    const double dt = sp.dt, h = 0.5 * dt;
    VectorXd q = sp.x0.head(n), v = sp.x0.tail(n), xi = VectorXd::Zero(n), s0 = VectorXd::Zero(n);
    VectorXd u(n), acc(n), e(n), de(n), s(n);
    VectorXd kq[4], kv[4], kx[4];
    for (int j = 0; j < 4; ++j) { kq[j].resize(n); kv[j].resize(n); kx[j].resize(n); }
    VectorXd qs(n), vs(n), xs(n);
    e2.setZero(n);
    u2.setZero(n);
    reference(0.0, true);
    if (sp.law == 0 && sp.zero_start) s0 = (dqr - v) + sp.g1.cwiseProduct(qr - q);
    e2 += (qr - q).cwiseAbs2();
    if (q_out) std::memcpy(q_out, q.data(), n * sizeof(double));
    for (long k = 0; k < sp.N; ++k) {
      const double t = k * dt;
      reference(t, true);
      e = qr - q;
      de = dqr - v;
      if (sp.law == 0) {
        acc = ddqr + sp.g1.cwiseProduct(de) + sp.g2.cwiseProduct(e);
        u = pinocchio::rnea(model, data, q, v, acc);
        s = de + sp.g1.cwiseProduct(e) + sp.g2.cwiseProduct(xi) - s0;
        for (int i = 0; i < n; ++i) {
          const double sw = sp.g4[i] > 0 ? std::fmin(std::fmax(s[i] / sp.g4[i], -1.0), 1.0)
                                         : (s[i] > 0) - (s[i] < 0);
          u[i] += sp.g3[i] * sw;
        }
      } else {
        acc = ddqr + sp.g2.cwiseProduct(de) + sp.g1.cwiseProduct(e);
        u = pinocchio::rnea(model, data, q, v, acc);
      }
      u2 += u.cwiseAbs2();
      if (u_out) std::memcpy(u_out + k * n, u.data(), n * sizeof(double));
      // stage 1 at t (the reference's angles are those of the law)
      kq[0] = v;
      accel(q, v, u, kv[0]);
      kx[0] = e;
      const double ts[3] = {t + h, t + h, t + dt}, hs[3] = {h, h, dt};
      for (int j = 1; j < 4; ++j) {
        qs = q + hs[j - 1] * kq[j - 1];
        vs = v + hs[j - 1] * kv[j - 1];
        kq[j] = vs;
        accel(qs, vs, u, kv[j]);
        if (sp.law == 0) {
          if (j != 2) reference(ts[j - 1], false);   // the stage at t + dt/2 repeats
          kx[j] = qr - qs;
        }
      }
      const double h6 = dt / 6;
      q += h6 * (kq[0] + 2 * (kq[1] + kq[2]) + kq[3]);
      v += h6 * (kv[0] + 2 * (kv[1] + kv[2]) + kv[3]);
      if (sp.law == 0) xi += h6 * (kx[0] + 2 * (kx[1] + kx[2]) + kx[3]);
      reference(t + dt, false);
      e2 += (qr - q).cwiseAbs2();
      if (q_out) std::memcpy(q_out + (k + 1) * n, q.data(), n * sizeof(double));
    }
  }
};

}  // namespace

int main(int argc, char** argv) {
  if (argc != 5 && argc != 6) {
    std::fprintf(stderr, "usage: pinocchio_loop MODEL.bin SPEC.bin aba|crba REPEATS [OUT.bin]\n");
    return 2;
  }
  pinocchio::Model model;
  model.loadFromBinary(argv[1]);
  std::vector<double> raw;
  FILE* fp = std::fopen(argv[2], "rb");
  if (!fp) { std::fprintf(stderr, "cannot read %s\n", argv[2]); return 2; }
  double value;
  while (std::fread(&value, sizeof value, 1, fp) == 1) raw.push_back(value);
  std::fclose(fp);
  Spec sp;
  if (raw.size() < 5) { std::fprintf(stderr, "SPEC too short\n"); return 2; }
  sp.n = static_cast<int>(raw[0]);
  sp.N = static_cast<long>(raw[1]);
  sp.dt = raw[2];
  sp.law = static_cast<int>(raw[3]);
  sp.zero_start = raw[4] != 0;
  const int n = sp.n;
  if (raw.size() != static_cast<size_t>(5 + 10 * n) || model.nq != n || model.nv != n
      || (sp.law != 0 && sp.law != 1)) {
    std::fprintf(stderr, "SPEC holds %zu numbers for n = %d (model nq %d, nv %d), law %d\n",
                 raw.size(), n, model.nq, model.nv, sp.law);
    return 2;
  }
  const bool crba = std::strcmp(argv[3], "crba") == 0;
  if (!crba && std::strcmp(argv[3], "aba") != 0) {
    std::fprintf(stderr, "SOLVER %s: choose aba or crba\n", argv[3]);
    return 2;
  }
  const double* p = raw.data() + 5;
  auto take = [&](int size) { VectorXd out = Eigen::Map<const VectorXd>(p, size); p += size; return out; };
  sp.x0 = take(2 * n);
  VectorXd r = take(4 * n);
  sp.c.resize(n); sp.a.resize(n); sp.w.resize(n); sp.phase.resize(n);
  for (int i = 0; i < n; ++i) {
    sp.c[i] = r[4 * i]; sp.a[i] = r[4 * i + 1]; sp.w[i] = r[4 * i + 2]; sp.phase[i] = r[4 * i + 3];
  }
  sp.g1 = take(n); sp.g2 = take(n); sp.g3 = take(n); sp.g4 = take(n);
  const long repeats = std::atol(argv[4]);
  Loop loop(model, sp, crba);
  VectorXd e2, u2;
  std::vector<double> q_out, u_out;
  if (argc == 6) { q_out.resize((sp.N + 1) * n); u_out.resize(sp.N * n); }
  loop.run(e2, u2, nullptr, nullptr);   // warm
  for (long r = 0; r < repeats; ++r) {
    const double t0 = thread_ns();
    loop.run(e2, u2, nullptr, nullptr);
    std::printf("%.3f\n", (thread_ns() - t0) / sp.N);
  }
  if (argc == 6) {
    loop.run(e2, u2, q_out.data(), u_out.data());
    FILE* out = std::fopen(argv[5], "wb");
    if (!out || std::fwrite(q_out.data(), sizeof(double), q_out.size(), out) != q_out.size()
        || std::fwrite(u_out.data(), sizeof(double), u_out.size(), out) != u_out.size()) {
      std::fprintf(stderr, "cannot write %s\n", argv[5]);
      return 2;
    }
    std::fclose(out);
  }
  std::printf("e2");
  for (int i = 0; i < n; ++i) std::printf(" %.17g", e2[i]);
  std::printf("\nu2");
  for (int i = 0; i < n; ++i) std::printf(" %.17g", u2[i]);
  std::printf("\n");
  return 0;
}
