import os
import sys

# On a shared machine OpenMP threads that spin-wait steal the cores they wait for; yield instead.
# Must be set before torch (and its OpenMP runtime) is imported.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

from .cli import main  # noqa: E402

sys.exit(main())
