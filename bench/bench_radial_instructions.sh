#!/bin/sh
# Load-free cost of one radial solve: user-space instructions counted by valgrind
# (cachegrind, no cache simulation), the difference between a run of N + 1 solves and
# one of 1 solve (import and the first, warm-up solve cancel), divided by N.
# The CPU times of bench/bench_speed.py depend on the shared machine's load; this does not.
# Run from the project root:  sh bench/bench_radial_instructions.sh [vm|mn] [N] [PROJECT_DIR]
# (delta = theta_w = 30 deg, mu_w = 0.3 as in the speed table; PROJECT_DIR: the fem_hopper
# to measure, default this one: another checkout compares two versions.)
law=${1:-mn}
n=${2:-20}
dir=${3:-$(pwd)}
py=${PYTHON:-.venv/bin/python}
code='import math, sys
sys.path.insert(0, sys.argv[3])
from fem_hopper.materials import make_material
from fem_hopper.radial import solve_radial
mat = make_material(sys.argv[1], 30.0)
for _ in range(int(sys.argv[2]) + 1):
    solve_radial(mat, math.radians(30.0), 0.3)'
count() {
    OPENBLAS_NUM_THREADS=1 valgrind --tool=cachegrind --cache-sim=no --cachegrind-out-file=/dev/null \
        "$py" -c "$code" "$law" "$1" "$dir" 2>&1 >/dev/null | awk '/I *refs/ {gsub(",", "", $NF); print $NF}'
}
a=$(count 0)
b=$(count "$n")
echo "$law: $(( (b - a) / n )) instructions per solve ($dir)"
