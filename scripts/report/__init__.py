"""The reproduction report (docs/REPORT.md): one module per part, run by scripts/reproduce.py.

* base — the report object, its sections, the number format, the guard that turns a failure
  into a "not available" row, the thesis's reference figures;
* runs — every shipped scenario through the `osmc` binary, and what the sections read from the runs;
* training — the five models of thesis Table 6.1;
* chapter6 — kinematic and dynamic decoupling, the long run, feed-forward (Fig. 6.8–6.17);
* chapter7 — OSMC against the projector and the naive augmentation, square tracing, the run table;
* figures, figures_dynamics, figures_geometry — the thesis figures the report draws itself;
* spatial — integrability, the Panda, MuJoCo, a sweep;
* nullspace — null-space control on 7-DoF arms (`osmc.nullspace_benchmark`);
* control — coupling terms per phase, the loop, springs, animations;
* performance — timings, each against a baseline measured beside it;
* main — the command line and the order of the sections.
"""
