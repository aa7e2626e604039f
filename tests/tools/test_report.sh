#!/usr/bin/env bash
# arm_report on fabricated run directories: linked images exist and are
# non-empty, pass/fail at a glance, clear errors for missing or bad files,
# the index page.  The checks themselves are tests/tools/report_checks.py.
set -euo pipefail
exec python3 "$(dirname "$0")/report_checks.py"
