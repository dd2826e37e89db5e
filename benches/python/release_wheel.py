"""The check every Python bench makes first: the installed osmc wheel is the release build.

scripts/test.sh installs a wheel of cargo's `dev` profile (debug assertions, no LTO) to reuse what
`cargo test` compiled; timing that one would record the wrong numbers.
"""

import sys

import osmc


def require_release_wheel() -> None:
    """Exits with a message naming the fix when the installed wheel has debug assertions."""
    if osmc.DEBUG_ASSERTIONS:
        sys.exit("error: the installed osmc wheel is the test suite's build (debug assertions on); "
                 "run `bash scripts/setup.sh` to install the release wheel before timing anything")
