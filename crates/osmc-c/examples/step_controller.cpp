// osmc's C interface from C++: the shipped Panda URDF, its trained self-motion coordinate
// (models/panda_pose_inverse_mass) and the analytic swivel angle, three controllers of the
// registry, each stepped through the same few states; every torque printed with %.17g so
// that a test can compare it, digit for digit, with osmc-core called from Rust.
//
//   usage: step_controller [REPOSITORY_ROOT]      (default ".")
//
// One line per step:
//   <controller> <coordinates> <k> q <n> qd <n> pos <m> vel <m> acc <m> tau <n>
//
// Build from the repository root (crates/osmc-c/README.md):
//   cargo build --release -p osmc-c
//   g++ -std=c++17 -O2 -I crates/osmc-c/include crates/osmc-c/examples/step_controller.cpp
//       -L target/release -losmc_c -Wl,-rpath,$PWD/target/release -o step_controller

#include "osmc.h"

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

namespace {

// Handles freed when they go out of scope.
struct RobotFree { void operator()(OsmcRobot* p) const { osmc_robot_free(p); } };
struct CoordinatesFree { void operator()(OsmcCoordinates* p) const { osmc_coordinates_free(p); } };
struct ControllerFree { void operator()(OsmcController* p) const { osmc_controller_free(p); } };
using Robot = std::unique_ptr<OsmcRobot, RobotFree>;
using Coordinates = std::unique_ptr<OsmcCoordinates, CoordinatesFree>;
using Controller = std::unique_ptr<OsmcController, ControllerFree>;

// A failed call ends the program with the library's message (which names the culprit).
void check(OsmcStatus status, const char* what) {
  if (status != OSMC_STATUS_OK) {
    std::fprintf(stderr, "%s: %s: %s\n", what, osmc_status_name(status), osmc_last_error_message());
    std::exit(1);
  }
}

void print(const char* label, const std::vector<double>& v) {
  std::printf(" %s", label);
  for (double x : v) std::printf(" %.17g", x);
}

struct Case {
  const char* controller;
  const char* coordinates;  // "model", "swivel" or "none"
  const char* params;       // the keys of a scenario's [controller] table, as JSON
};

const Case CASES[] = {
    {"projected_osmc", "model",
     R"({"stiffness_x": [1500, 1500, 1500, 150, 150, 150], "stiffness_xi": 20,
         "damping_ratio": 0.7, "projection": "auto", "compensate_velocity": true})"},
    {"projected_osmc", "swivel",
     R"({"stiffness_x": [1500, 1500, 1500, 150, 150, 150], "stiffness_xi": 20,
         "damping_ratio": 0.7})"},
    // The posture PD on joint 3 takes the gain after the task's (stiffness_xi).
    {"cartesian_impedance", "none",
     R"({"stiffness_x": [1500, 1500, 1500, 150, 150, 150], "stiffness_xi": 10,
         "damping_ratio": 1.0, "joints": [3]})"},
};

// The Panda's ready pose of the scenarios (scenarios/g_panda_projected_elbow.toml).
const std::vector<double> Q0 = {0.0, -0.3, 0.0, -2.2, 0.0, 0.8, -1.6};
const int STEPS = 4;

}  // namespace

int main(int argc, char** argv) {
  const std::string root = argc > 1 ? argv[1] : ".";
  const std::string urdf = root + "/models/urdf/panda.urdf";
  const std::string model = root + "/models/panda_pose_inverse_mass";

  OsmcRobot* raw_robot = nullptr;
  check(osmc_robot_from_urdf_file(urdf.c_str(), "panda_hand_tcp", &raw_robot), "robot");
  Robot robot(raw_robot);
  const size_t n = osmc_robot_dof(robot.get());

  // The hand's pose at q0 (position, rotation vector): the set point is 2 cm away from it.
  std::vector<double> x0(6);
  check(osmc_robot_task_vector(robot.get(), "pose", Q0.data(), n, x0.data(), x0.size()), "x0");

  for (const Case& c : CASES) {
    OsmcCoordinates* raw_coords = nullptr;
    if (std::string(c.coordinates) == "model") {
      check(osmc_coordinates_load(model.c_str(), &raw_coords), "model");
    } else if (std::string(c.coordinates) == "swivel") {
      check(osmc_coordinates_analytic(robot.get(), "swivel", nullptr, 0, &raw_coords), "swivel");
    }
    Coordinates coords(raw_coords);
    OsmcController* raw_ctrl = nullptr;
    check(osmc_controller_new(c.controller, robot.get(), coords.get(), "pose", c.params, &raw_ctrl),
          c.controller);
    Controller ctrl(raw_ctrl);
    const size_t m = osmc_controller_setpoint_dim(ctrl.get());

    // Step 0 at q0 holds x0 and zeros beyond the task; the steps after it hold x0 moved by
    // 2 cm and, for an OSMC controller, the ξ step 0 measured moved by 0.1.
    std::vector<double> q(Q0), qd(n, 0.0), pos(m, 0.0), vel(m, 0.0), acc(m, 0.0), tau(n, 0.0);
    for (size_t i = 0; i < 6; ++i) pos[i] = x0[i];
    for (int k = 0; k <= STEPS; ++k) {
      if (k == 1) {
        pos[0] += 0.02;
        if (coords) {
          std::vector<double> xi(osmc_coordinates_dim(coords.get()));
          check(osmc_controller_xi(ctrl.get(), xi.data(), xi.size()), "xi");
          for (size_t i = 0; i < xi.size(); ++i) pos[6 + i] = xi[i] + 0.1;
        } else {
          for (size_t i = 6; i < m; ++i) pos[i] = Q0[2] + 0.1;  // the posture joint q3
        }
      }
      for (size_t j = 0; j < n; ++j) {
        q[j] = Q0[j] + 0.01 * k * (static_cast<double>(j) - 3.0);
        qd[j] = 0.05 * k * (j % 2 == 0 ? 1.0 : -1.0);
      }
      if (k >= 1) vel[0] = 0.01 * k;
      // acc as NULL: zeros.
      check(osmc_controller_step(ctrl.get(), q.data(), qd.data(), n, pos.data(), vel.data(),
                                 nullptr, m, tau.data(), tau.size()),
            "step");
      std::printf("%s %s %d", c.controller, c.coordinates, k);
      print("q", q);
      print("qd", qd);
      print("pos", pos);
      print("vel", vel);
      print("acc", acc);
      print("tau", tau);
      std::printf("\n");
    }
  }
  return 0;
}
