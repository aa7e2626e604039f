#!/usr/bin/env bash
# Install what `make fuzz` needs and tools/install-deps.sh deliberately does
# not: Debian's clang and its libFuzzer/sanitizer runtime.  Only when
# something is missing; as root it installs, otherwise it prints the exact
# apt-get line and fails.  Prints the clang and clang++ to use (one line:
# "CC CXX").
set -euo pipefail
. "$(dirname "$0")/apt-ensure.sh"

debs=(clang libclang-rt-14-dev)
apt_ensure install-fuzz-deps "${debs[@]}"
# The runtime must really be there: a clang without it fails only at link time.
lib=$(clang -print-file-name=libclang_rt.fuzzer-x86_64.a 2>/dev/null || true)
if [[ ! -f "$lib" ]]; then
  echo "install-fuzz-deps: clang has no libFuzzer runtime (libclang_rt.fuzzer-x86_64.a)" >&2
  exit 1
fi
echo "clang clang++"
