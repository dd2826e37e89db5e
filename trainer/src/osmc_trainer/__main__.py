import sys

# The OpenMP wait policy is left to the runtime (spin briefly, then sleep). Forcing PASSIVE, as this
# entry point once did against spin-waiting threads on a loaded shared machine, made every training
# step about 3x slower on an idle one (benches/python/bench_train.py, benches/BASELINES.md). On a
# machine crowded with other jobs, `OMP_WAIT_POLICY=PASSIVE python -m osmc_trainer ...` still helps.
try:
    from . import signals

    signals.install()  # first: SIGINT/SIGTERM/SIGHUP end even the start-up cleanly
    from .cli import main
except KeyboardInterrupt as e:
    print(f"interrupted ({getattr(e, 'signal_name', 'SIGINT')}) during start-up; nothing was written", file=sys.stderr)
    sys.exit(getattr(e, "exit_code", 130))

sys.exit(main())
