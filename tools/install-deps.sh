#!/usr/bin/env bash
# Install every system package armsil needs, only when something is missing.
#
# Called by the Makefile through a stamp (build/deps.mk), so a fresh Debian
# machine needs nothing but `make run` or `make test`.  As root it installs;
# otherwise it prints the exact apt-get line and fails.  It then writes the
# compiler/linker flags it discovered with pkg-config to the file named by $1.
set -euo pipefail
. "$(dirname "$0")/apt-ensure.sh"

out=${1:-}

debs=(
  build-essential pkg-config
  libeigen3-dev libcmocka-dev
  liblcm-dev liblcm-bin libglib2.0-dev
  libosmesa6-dev libpng-dev
  gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm
  nlohmann-json3-dev libcli11-dev libsodium-dev valgrind iproute2
  libqhull-dev libglpk-dev
  openmpi-bin libopenmpi-dev
)

apt_ensure install-deps "${debs[@]}"

# Python tools (reports, plots, log reading) use the python3 on PATH, which
# may be a pyenv build that cannot see Debian's python3-* packages: use pip.
py=${PYTHON:-python3}
if ! "$py" -c 'import lcm, numpy, matplotlib' 2>/dev/null; then
  echo "install-deps: installing Python packages with pip (lcm numpy matplotlib)" >&2
  "$py" -m pip install --quiet --disable-pip-version-check lcm numpy matplotlib
fi

if [[ -n "$out" ]]; then
  mkdir -p "$(dirname "$out")"
  {
    echo "# written by tools/install-deps.sh; delete to re-detect"
    echo "LCM_CFLAGS := $(pkg-config --cflags lcm)"
    echo "LCM_LIBS := $(pkg-config --libs lcm)"
    echo "EIGEN_CFLAGS := $(pkg-config --cflags eigen3)"
    echo "CMOCKA_LIBS := $(pkg-config --libs cmocka)"
    echo "OSMESA_LIBS := -lOSMesa"
    echo "PNG_LIBS := $(pkg-config --libs libpng)"
    echo "MPI_CFLAGS := $(pkg-config --cflags ompi-c)"
    echo "MPI_LIBS := $(pkg-config --libs ompi-c)"
    echo "SODIUM_CFLAGS := $(pkg-config --cflags libsodium)"
    echo "SODIUM_LIBS := $(pkg-config --libs libsodium)"
  } > "$out.tmp"
  mv "$out.tmp" "$out"
fi
