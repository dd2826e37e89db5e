import sys

# The OpenMP wait policy is left to the runtime (spin briefly, then sleep). Forcing PASSIVE, as this
# entry point once did against spin-waiting threads on a loaded shared machine, made every training
# step about 3x slower on an idle one (benches/python/bench_train.py, benches/BASELINES.md). On a
# machine crowded with other jobs, `OMP_WAIT_POLICY=PASSIVE python -m osmc_trainer ...` still helps.
from .cli import main

sys.exit(main())
