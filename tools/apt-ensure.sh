# Sourced by the installers (tools/install-deps.sh, tools/install-fuzz-deps.sh):
# one way to make sure Debian packages are there.
#
#   apt_ensure TAG PACKAGE...
#
# Installs the packages that are missing, and only those.  As root it runs
# apt-get (waiting up to 10 minutes for another apt that holds the lock, as
# on a shared machine); otherwise it prints the exact apt-get line to run
# and exits 1.  TAG prefixes its messages (e.g. "install-deps").
apt_ensure() {
  local tag=$1 p st line
  shift
  local missing=()
  for p in "$@"; do
    st=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
    [[ "$st" == "install ok installed" ]] || missing+=("$p")
  done
  ((${#missing[@]})) || return 0
  line="apt-get install -y --no-install-recommends ${missing[*]}"
  if [[ $(id -u) -eq 0 ]]; then
    echo "$tag: installing ${missing[*]}" >&2
    export DEBIAN_FRONTEND=noninteractive
    apt-get -o DPkg::Lock::Timeout=600 update -qq
    $line -o DPkg::Lock::Timeout=600 >&2
  else
    echo "$tag: missing Debian packages; run as root:" >&2
    echo "  sudo apt-get update && sudo $line" >&2
    exit 1
  fi
}
