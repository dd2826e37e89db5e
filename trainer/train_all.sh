#!/bin/sh
# Retrain the five shipped models of thesis Table 6.1 into models/<name>/ (and, where the default is
# compact, the thesis-sized network into models/thesis/<name>/) and time the thesis's 4-DoF
# hyper-parameter run into trainer/results/ (its weights are not kept). Run from the repository root
# with `osmc` and this package importable. Sequential: the machine has two shared cores.
set -e
cd "$(dirname "$0")/.."
for cfg in m1_2dof_x_identity m2_3dof_xy_identity m3_3dof_x_identity m4_4dof_xy_identity m5_3dof_x_inverse_mass; do
    python -m osmc_trainer train "trainer/configs/$cfg.toml" --out "models/$cfg" "$@"
    # Where the default is compact, the thesis-sized network of Table 6.1 beside it.
    if [ -f "trainer/configs/thesis/$cfg.toml" ]; then
        python -m osmc_trainer train "trainer/configs/thesis/$cfg.toml" --out "models/thesis/$cfg" "$@"
    fi
done
python -m osmc_trainer train trainer/configs/speed_4dof_xy_hyper.toml --out trainer/results/speed_4dof_xy_hyper --no-eval "$@"
rm -f trainer/results/speed_4dof_xy_hyper/model.safetensors  # the folder stays a training output (manifest.json)
