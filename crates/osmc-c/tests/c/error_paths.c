/* The failures a C caller meets, seen from C (and the header compiled as C99): each case
 * prints one line "<case> <status name> <message>" for tests/c_programs.rs to check.
 *
 *   usage: error_paths REPOSITORY_ROOT */

#include "osmc.h"

#include <math.h>
#include <stdio.h>

static void report(const char *what, OsmcStatus status) {
  printf("%s %s %s\n", what, osmc_status_name((int)status), status == OSMC_STATUS_OK ? "" : osmc_last_error_message());
}

int main(int argc, char **argv) {
  char path[4096];
  OsmcRobot *robot = NULL;
  OsmcController *ctrl = NULL;
  double q[7] = {0.0, -0.3, 0.0, -2.2, 0.0, 0.8, -1.6};
  double qd[7] = {0};
  double pos[7] = {0};
  double tau[7] = {0};

  if (argc < 2) return 2;

  report("missing_file", osmc_robot_from_urdf_file("no/such/robot.urdf", NULL, &robot));
  report("bad_urdf_text", osmc_robot_from_urdf_string("<robot name='r'><link name='a'/>", NULL, &robot));
  report("null_path", osmc_robot_from_urdf_file(NULL, NULL, &robot));

  snprintf(path, sizeof path, "%s/models/urdf/panda.urdf", argv[1]);
  report("robot", osmc_robot_from_urdf_file(path, "panda_hand_tcp", &robot));
  report("unknown_controller", osmc_controller_new("no_such_controller", robot, NULL, "pose", NULL, &ctrl));
  report("missing_coordinates", osmc_controller_new("projected_osmc", robot, NULL, "pose", NULL, &ctrl));
  report("bad_parameter", osmc_controller_new("cartesian_impedance", robot, NULL, "pose", "{\"stiffness\": 100, \"damping_ratio\": -1}", &ctrl));
  report("bad_json", osmc_controller_new("cartesian_impedance", robot, NULL, "pose", "{\"damping_ratio\": ", &ctrl));
  report("controller", osmc_controller_new("cartesian_impedance", robot, NULL, "pose", "{\"stiffness\": 100, \"joints\": [3]}", &ctrl));

  report("short_q", osmc_controller_step(ctrl, q, qd, 6, pos, NULL, NULL, 7, tau, 7));
  report("short_setpoint", osmc_controller_step(ctrl, q, qd, 7, pos, NULL, NULL, 5, tau, 7));
  report("short_output", osmc_controller_step(ctrl, q, qd, 7, pos, NULL, NULL, 7, tau, 3));
  q[4] = NAN;
  report("nan_q", osmc_controller_step(ctrl, q, qd, 7, pos, NULL, NULL, 7, tau, 7));
  q[4] = 0.0;
  report("null_controller", osmc_controller_step(NULL, q, qd, 7, pos, NULL, NULL, 7, tau, 7));
  report("step", osmc_controller_step(ctrl, q, qd, 7, pos, NULL, NULL, 7, tau, 7));

  /* Freeing NULL does nothing. */
  osmc_controller_free(NULL);
  osmc_coordinates_free(NULL);
  osmc_robot_free(NULL);
  osmc_controller_free(ctrl);
  osmc_robot_free(robot);
  return 0;
}
