// Time Pinocchio's computeJointTorqueRegressor(q, v, a) per call in C++ on a model saved with saveToBinary.
//
//   pinocchio_regressor MODEL.bin STATES.bin COUNT N ROUNDS CALLS
//
// STATES.bin holds COUNT records of [q (N), v (N), a (N)] doubles (the layout of
// Y_per_call.c). Each round prints ns per call; a checksum is printed last.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/regressor.hpp>
#include <pinocchio/serialization.hpp>

int main(int argc, char** argv) {
  if (argc != 7) { std::fprintf(stderr, "usage: pinocchio_regressor MODEL STATES COUNT N ROUNDS CALLS\n"); return 2; }
  pinocchio::Model model;
  model.loadFromBinary(argv[1]);
  pinocchio::Data data(model);
  const long count = std::atol(argv[3]), n = std::atol(argv[4]);
  const long rounds = std::atol(argv[5]), calls = std::atol(argv[6]);
  if (model.nv != n) { std::fprintf(stderr, "model has nv = %d, not %ld\n", model.nv, n); return 2; }
  std::vector<double> raw(count * 3 * n);
  FILE* fp = std::fopen(argv[2], "rb");
  if (!fp || std::fread(raw.data(), sizeof(double), raw.size(), fp) != raw.size()) {
    std::fprintf(stderr, "cannot read %s\n", argv[2]); return 2;
  }
  std::fclose(fp);
  std::vector<Eigen::VectorXd> q(count), v(count), tau(count);
  for (long k = 0; k < count; ++k) {
    q[k] = Eigen::Map<Eigen::VectorXd>(raw.data() + 3 * n * k, n);
    v[k] = Eigen::Map<Eigen::VectorXd>(raw.data() + 3 * n * k + n, n);
    tau[k] = Eigen::Map<Eigen::VectorXd>(raw.data() + 3 * n * k + 2 * n, n);
  }
  double checksum = 0;
  for (long r = 0; r < rounds; ++r) {
    auto t0 = std::chrono::steady_clock::now();
    for (long k = 0; k < calls; ++k) {
      const long i = k % count;
      pinocchio::computeJointTorqueRegressor(model, data, q[i], v[i], tau[i]);
      checksum += data.jointTorqueRegressor(0, 0);
    }
    auto t1 = std::chrono::steady_clock::now();
    std::printf("%.3f\n", std::chrono::duration<double, std::nano>(t1 - t0).count() / calls);
  }
  std::printf("checksum %.17g\n", checksum);
  return 0;
}
