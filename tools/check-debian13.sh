#!/usr/bin/env bash
# check-debian13.sh: run the project's `make test` on Debian 13 (trixie) in a chroot.
#
# What it does
#   1. installs debootstrap with apt-get if it is missing (through sudo when not root);
#   2. builds a minimal Debian 13 root with debootstrap, or reuses the one already built
#      (default /var/tmp/fem_hopper-debian13, outside the git tree); apt sources for
#      trixie, trixie-updates and trixie-security are written into it;
#   3. clones the repository's current HEAD into a temporary folder (so only committed
#      work is tested, never the working tree), bind-mounts that clone at
#      /work/fem_hopper inside the root and mounts /proc, /sys, /dev, /dev/pts and
#      /dev/shm (all unmounted again by an EXIT trap);
#   4. runs `make setup` then `make test` inside the root with chroot: the Makefile
#      itself apt-installs Debian 13's python3-dolfinx, gmsh, ... and makes .venv;
#   5. prints the dolfinx, gmsh, numpy (and ufl, basix, petsc4py) versions seen inside,
#      the time of each phase, and exits with the status of `make test`.
#
# How to run it (as root, or as a user with sudo; from anywhere inside the repository)
#   tools/check-debian13.sh                     # build or reuse the root, run make test
#   tools/check-debian13.sh --demo              # also time the demo cold and after set-up
#   tools/check-debian13.sh --demo --no-test    # only set-up and the demo timings
#   PYTEST_ARGS='-x -k radial' tools/check-debian13.sh    # extra pytest arguments
#   tools/check-debian13.sh -- -x -k radial     # the same, given after --
#
# Options
#   --root DIR     the Debian 13 root (default $FEM_HOPPER_DEBIAN13_ROOT or
#                  /var/tmp/fem_hopper-debian13); a DIR inside the repository must be
#                  git-ignored (.debian13/ is)
#   --keep-root    keep the root for the next run (the default: it is reused, packages
#                  installed by an earlier run included)
#   --remove-root  delete the root after the run
#   --rebuild      delete the root first and debootstrap it afresh
#   --demo         after the tests, run bench/bench_cold_start.py --cold-demo inside the
#                  root: the demo on an empty form cache, then set-up's warm-up and the
#                  first demo after it (the issue's cold-start target), each on its own
#                  temporary cache; its Debian 13 section is merged into the host's
#                  bench/results/cold_start.md (the other sections are kept)
#   --no-test      skip `make test` (with --demo: only the timings)
#   -h, --help     this text
#
# Environment
#   FEM_HOPPER_DEBIAN13_ROOT  the root folder (as --root)
#   DEBIAN_MIRROR             default http://deb.debian.org/debian
#   DEBIAN_SECURITY_MIRROR    default http://deb.debian.org/debian-security
#   PYTEST_ARGS               forwarded to the Makefile's `make test PYTEST_ARGS=...`
#
# What it needs
#   Linux, root (or sudo), network access to a Debian mirror and to PyPI (the Makefile
#   pip-installs pyvista and ezdxf), about 3 GiB of disk for the root, and git, chroot
#   and mount (util-linux).  First run: debootstrap ~2 min, Debian packages ~5 min,
#   test suite ~5-10 min on 2 cores; later runs reuse the root and its packages.

set -euo pipefail

usage() { sed -n '2,/^$/{s/^# \{0,1\}//;p}' "$0"; }

ROOT=${FEM_HOPPER_DEBIAN13_ROOT:-/var/tmp/fem_hopper-debian13}
MIRROR=${DEBIAN_MIRROR:-http://deb.debian.org/debian}
SECURITY_MIRROR=${DEBIAN_SECURITY_MIRROR:-http://deb.debian.org/debian-security}
PYTEST_ARGS=${PYTEST_ARGS:-}
SUITE=trixie
KEEP_ROOT=1
REBUILD=0
DEMO=0
RUN_TESTS=1

while [ $# -gt 0 ]; do
  case "$1" in
    --root) ROOT=$2; shift 2 ;;
    --root=*) ROOT=${1#--root=}; shift ;;
    --keep-root) KEEP_ROOT=1; shift ;;
    --remove-root) KEEP_ROOT=0; shift ;;
    --rebuild) REBUILD=1; shift ;;
    --demo) DEMO=1; shift ;;
    --no-test) RUN_TESTS=0; shift ;;
    -h|--help) usage; exit 0 ;;
    --) shift; PYTEST_ARGS="${PYTEST_ARGS:+$PYTEST_ARGS }$*"; break ;;
    *) echo "check-debian13: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done

log() { printf '\n=== check-debian13: %s\n' "$*"; }
die() { echo "check-debian13: $*" >&2; exit 1; }

SUDO=""
if [ "$(id -u)" != 0 ]; then
  command -v sudo >/dev/null || die "needs root, or sudo"
  SUDO=sudo
fi

REPO=$(git -C "$(dirname "$0")" rev-parse --show-toplevel) || die "not inside a git repository"
HEAD_SHA=$(git -C "$REPO" rev-parse HEAD)
mkdir -p "$(dirname "$ROOT")"
ROOT=$(realpath -m "$ROOT")
[ "$ROOT" != / ] || die "refusing --root /"
case "$ROOT/" in
  "$REPO"/*)
    git -C "$REPO" check-ignore -q "$ROOT" ||
      die "$ROOT is inside the repository but not git-ignored (use .debian13/ or a folder outside)" ;;
esac

MARK_OURS=$ROOT/.fem_hopper-debian13-root       # written before debootstrap starts
MARK_DONE=$ROOT/.fem_hopper-debian13-complete   # written once the root is usable
CHROOT_SRC=/work/fem_hopper                      # where the clone appears inside the root

declare -A SECONDS_OF=()
phase_start() { PHASE=$1; PHASE_T0=$(date +%s); log "$PHASE"; }
phase_end() { SECONDS_OF[$PHASE]=$(( $(date +%s) - PHASE_T0 )); }
PHASES=()
T_ALL=$(date +%s)

# Everything mounted below $ROOT, deepest first.
mounts_under_root() {
  awk -v r="$ROOT" '$5 == r || index($5, r "/") == 1 {print $5}' /proc/self/mountinfo | sort -r
}

CLONE_DIR=""
cleanup() {
  local status=$?
  set +e
  # Processes left running inside the root (e.g. an MPI daemon) were started by us.
  local p
  for p in /proc/[0-9]*; do
    [ "$(readlink "$p/root" 2>/dev/null)" = "$ROOT" ] && $SUDO kill "${p#/proc/}" 2>/dev/null
  done
  local m
  for m in $(mounts_under_root); do
    $SUDO umount "$m" 2>/dev/null || $SUDO umount -l "$m"
  done
  [ -n "$CLONE_DIR" ] && $SUDO rm -rf "$CLONE_DIR"
  if [ "$KEEP_ROOT" = 0 ] && [ -f "$MARK_OURS" ] && [ -z "$(mounts_under_root)" ]; then
    echo "check-debian13: removing $ROOT"
    $SUDO rm -rf --one-file-system "$ROOT"
  fi
  exit "$status"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

remove_root() {
  [ -z "$(mounts_under_root)" ] || die "something is still mounted under $ROOT"
  if [ -d "$ROOT" ] && [ -n "$(ls -A "$ROOT")" ] && [ ! -f "$MARK_OURS" ] && [ ! -d "$ROOT/debootstrap" ]; then
    die "$ROOT exists, is not empty and was not made by this script: remove it or use --root"
  fi
  $SUDO rm -rf --one-file-system "$ROOT"
}

# ---------------------------------------------------------------- 1. debootstrap
phase_start "debootstrap (host)"; PHASES+=("$PHASE")
if ! command -v debootstrap >/dev/null && [ ! -x /usr/sbin/debootstrap ]; then
  echo "installing debootstrap"
  $SUDO apt-get update -q
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q debootstrap
fi
phase_end

# ---------------------------------------------------------------- 2. the root
phase_start "Debian 13 root at $ROOT"; PHASES+=("$PHASE")
[ "$REBUILD" = 1 ] && [ -e "$ROOT" ] && { echo "rebuilding: removing the old root"; remove_root; }
if [ -f "$MARK_DONE" ]; then
  echo "reusing the root built $(cat "$MARK_DONE")"
else
  [ -e "$ROOT" ] && { echo "an unfinished root is there: starting again"; remove_root; }
  $SUDO mkdir -p "$ROOT"
  echo "fem_hopper tools/check-debian13.sh" | $SUDO tee "$MARK_OURS" >/dev/null
  # minbase + make and certificates: the Makefile apt-installs everything else.
  $SUDO debootstrap --variant=minbase --include=make,ca-certificates \
    "$SUITE" "$ROOT" "$MIRROR"
  $SUDO rm -f "$ROOT/etc/apt/sources.list"
  $SUDO tee "$ROOT/etc/apt/sources.list.d/debian.sources" >/dev/null <<EOF
Types: deb
URIs: $MIRROR
Suites: $SUITE $SUITE-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg

Types: deb
URIs: $SECURITY_MIRROR
Suites: $SUITE-security
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
EOF
  # No recommends (as a minimal CI image) and no man pages or docs.
  $SUDO tee "$ROOT/etc/apt/apt.conf.d/90fem-hopper" >/dev/null <<'EOF'
APT::Install-Recommends "false";
APT::Install-Suggests "false";
EOF
  date -u +%Y-%m-%dT%H:%M:%SZ | $SUDO tee "$MARK_DONE" >/dev/null
fi
$SUDO cp -L /etc/resolv.conf "$ROOT/etc/resolv.conf"
[ -f /etc/hosts ] && $SUDO cp -L /etc/hosts "$ROOT/etc/hosts"
# The host's locally added certificate authorities (a TLS-inspecting proxy in front of
# PyPI, say): without them pip inside the root fails certificate verification.
if compgen -G "/usr/local/share/ca-certificates/*.crt" >/dev/null; then
  $SUDO mkdir -p "$ROOT/usr/local/share/ca-certificates"
  $SUDO cp -L /usr/local/share/ca-certificates/*.crt "$ROOT/usr/local/share/ca-certificates/"
  $SUDO chroot "$ROOT" /usr/sbin/update-ca-certificates >/dev/null
fi
phase_end

# ---------------------------------------------------------------- 3. clone and mounts
phase_start "clone of HEAD $HEAD_SHA and mounts"; PHASES+=("$PHASE")
CLONE_DIR=$(mktemp -d "${TMPDIR:-/tmp}/fem_hopper-debian13-clone.XXXXXX")
git clone -q --no-checkout "$REPO" "$CLONE_DIR/src"
git -C "$CLONE_DIR/src" checkout -q --detach "$HEAD_SHA"
[ -n "$(git -C "$REPO" status --porcelain --untracked-files=no)" ] &&
  echo "note: the working tree has uncommitted changes; they are NOT tested (HEAD only)"

mount_in_root() {  # mount_in_root TARGET mount-args...
  local target=$ROOT$1; shift
  $SUDO mkdir -p "$target"
  $SUDO mount "$@" "$target"
  $SUDO mount --make-private "$target"
}
mount_in_root /proc -t proc proc
mount_in_root /sys -t sysfs sysfs
mount_in_root /dev --bind /dev
mount_in_root /dev/pts --bind /dev/pts
mount_in_root /dev/shm -t tmpfs -o mode=1777 tmpfs
mount_in_root "$CHROOT_SRC" --bind "$CLONE_DIR/src"
phase_end

in_root() {  # in_root COMMAND...: run a bash command in the clone inside the root
  $SUDO chroot "$ROOT" /usr/bin/env -i HOME=/root LANG=C.UTF-8 TERM=dumb \
    PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin \
    DEBIAN_FRONTEND=noninteractive PYTEST_ARGS="$PYTEST_ARGS" "${PROXY_ENV[@]}" "${EXTRA_ENV[@]}" \
    /bin/bash -c "cd $CHROOT_SRC && $*"
}
EXTRA_ENV=()
PROXY_ENV=()  # the host's proxy settings, if any, for apt-get and pip inside
for v in http_proxy https_proxy no_proxy HTTP_PROXY HTTPS_PROXY NO_PROXY; do
  [ -n "${!v:-}" ] && PROXY_ENV+=("$v=${!v}")
done

# ---------------------------------------------------------------- 4. make setup, make test
phase_start "make setup (Debian packages, .venv) inside the root"; PHASES+=("$PHASE")
setup_status=0
in_root make setup || setup_status=$?
phase_end

VERSIONS="(not available: make setup failed)"
if [ "$setup_status" = 0 ]; then
  VERSIONS=$(in_root '.venv/bin/python - <<"EOF"
import platform, dolfinx, gmsh, numpy, ufl, basix, petsc4py, mpi4py, scipy
print(f"python {platform.python_version()}, dolfinx {dolfinx.__version__}, gmsh {gmsh.__version__}, "
      f"numpy {numpy.__version__}, ufl {ufl.__version__}, basix {basix.__version__}, "
      f"petsc4py {petsc4py.__version__}, mpi4py {mpi4py.__version__}, scipy {scipy.__version__}")
EOF
grep -o "VERSION_ID=.*" /etc/os-release' 2>&1) || true
  echo "$VERSIONS"
fi

test_status=$setup_status
if [ "$setup_status" = 0 ] && [ "$RUN_TESTS" = 1 ]; then
  phase_start "make test inside the root${PYTEST_ARGS:+ (PYTEST_ARGS=$PYTEST_ARGS)}"; PHASES+=("$PHASE")
  test_status=0
  in_root make test || test_status=$?
  phase_end
fi

DEMO_RESULT=""
if [ "$DEMO" = 1 ] && [ "$setup_status" = 0 ]; then
  phase_start "cold start: bench/bench_cold_start.py --cold-demo"; PHASES+=("$PHASE")
  # the bench empties dolfinx's JIT cache into temporary folders itself (XDG_CACHE_HOME);
  # it merges its section into a copy of the host's results file, copied back after
  RESULTS=bench/results/cold_start.md
  if [ -f "$REPO/$RESULTS" ]; then $SUDO cp "$REPO/$RESULTS" "$ROOT/tmp/fem_hopper-cold-start.results"
  else $SUDO rm -f "$ROOT/tmp/fem_hopper-cold-start.results"; fi
  EXTRA_ENV=(MPLBACKEND=Agg)
  demo_status=0
  in_root '.venv/bin/python bench/bench_cold_start.py --cold-demo --results /tmp/fem_hopper-cold-start.results' ||
    demo_status=$?
  EXTRA_ENV=()
  phase_end
  DEMO_RESULT="exit $demo_status, ${SECONDS_OF[$PHASE]} s"
  if [ "$demo_status" = 0 ] && [ -f "$ROOT/tmp/fem_hopper-cold-start.results" ]; then
    $SUDO cp "$ROOT/tmp/fem_hopper-cold-start.results" "$REPO/$RESULTS"
    DEMO_RESULT+=", merged into $RESULTS"
  fi
fi

# ---------------------------------------------------------------- 5. summary
log "summary"
echo "commit tested : $HEAD_SHA"
echo "root          : $ROOT"
echo "inside        : $(echo "$VERSIONS" | tr '\n' ' ')"
for p in "${PHASES[@]}"; do printf '  %6s s  %s\n' "${SECONDS_OF[$p]:-?}" "$p"; done
printf '  %6s s  total\n' "$(( $(date +%s) - T_ALL ))"
[ -n "$DEMO_RESULT" ] && echo "cold start    : $DEMO_RESULT"
if [ "$setup_status" != 0 ]; then
  echo "RESULT        : make setup FAILED (exit $setup_status)"
elif [ "$RUN_TESTS" = 0 ]; then
  echo "RESULT        : make test skipped (--no-test)"
  [ "$DEMO" = 1 ] && test_status=${demo_status:-0}
else
  echo "RESULT        : make test exit $test_status ($([ "$test_status" = 0 ] && echo passed || echo FAILED))"
fi
exit "$test_status"
