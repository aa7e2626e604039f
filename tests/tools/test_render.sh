#!/usr/bin/env bash
# arm_render pictures of known scenes: size, colours where the geometry
# projects, moving and empty scenes, no DISPLAY / softpipe, frames, C-space.
# The checks themselves are tests/tools/render_checks.py.
set -euo pipefail
exec python3 "$(dirname "$0")/render_checks.py"
