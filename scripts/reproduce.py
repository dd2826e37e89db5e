#!/usr/bin/env python3
"""Reproduce the thesis's chapter 6 and 7 results and write docs/REPORT.md with its figures.

The entry point of the report package scripts/report/ (`make reproduce` runs it through
scripts/reproduce.sh); `python scripts/reproduce.py --help` lists the options.
"""

import sys

from report.main import main

if __name__ == "__main__":
    sys.exit(main())
