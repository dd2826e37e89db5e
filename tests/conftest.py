"""Shared set-up of the end-to-end tests."""

import signal

# The tests interrupt child processes with SIGINT as Ctrl-C would. A shell that started this suite in
# the background set SIGINT to ignored, which every child would inherit (and rightly keep, as
# `nohup` users expect); a Python handler instead is reset to the default in each child.
signal.signal(signal.SIGINT, signal.default_int_handler)
