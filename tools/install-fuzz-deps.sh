#!/usr/bin/env bash
# Install what `make fuzz` needs and tools/install-deps.sh deliberately does
# not: Debian's clang and its libFuzzer/sanitizer runtime.  Only when
# something is missing; as root it installs, otherwise it prints the exact
# apt-get line and fails.  Prints the clang and clang++ to use (one line:
# "CC CXX").
set -euo pipefail

debs=(clang libclang-rt-14-dev)
missing=()
for p in "${debs[@]}"; do
  st=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [[ "$st" == "install ok installed" ]] || missing+=("$p")
done
if ((${#missing[@]})); then
  line="apt-get install -y --no-install-recommends ${missing[*]}"
  if [[ $(id -u) -eq 0 ]]; then
    echo "install-fuzz-deps: installing ${missing[*]}" >&2
    export DEBIAN_FRONTEND=noninteractive
    # Another apt may hold the lock (a shared machine): wait for it.
    apt-get -o DPkg::Lock::Timeout=600 update -qq
    $line -o DPkg::Lock::Timeout=600 >&2
  else
    echo "install-fuzz-deps: missing Debian packages; run as root:" >&2
    echo "  sudo apt-get update && sudo $line" >&2
    exit 1
  fi
fi
# The runtime must really be there: a clang without it fails only at link time.
lib=$(clang -print-file-name=libclang_rt.fuzzer-x86_64.a 2>/dev/null || true)
if [[ ! -f "$lib" ]]; then
  echo "install-fuzz-deps: clang has no libFuzzer runtime (libclang_rt.fuzzer-x86_64.a)" >&2
  exit 1
fi
echo "clang clang++"
