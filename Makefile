# fem_hopper: set-up, tests, demo and benchmarks.
#
#   make demo   install what is missing, then run the paper's square p = 20 MN hopper
#   make test   install what is missing, then run the test suite (CI calls this)
#   make bench  performance studies (error against wall time), results in bench/results/,
#               and the README's accuracy block from the convergence studies
#
# Debian's python3-dolfinx only imports under the system interpreter, so the project's
# .venv is made from /usr/bin/python3 with --system-site-packages and numpy is pinned to
# Debian's version (a pip numpy 2.x breaks Debian's petsc4py).  libegl1 and libegl-mesa0
# let pyvista's VTK render off screen without an X server (the demos' 3-D figures).

SHELL := /bin/bash
VENV := .venv
PY := $(VENV)/bin/python
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
DEBIAN_PACKAGES := python3-dolfinx python3-gmsh python3-scipy python3-matplotlib \
	python3-venv python3-pip python3-pytest python3-mpi4py python3-petsc4py \
	openmpi-bin libopenblas0-pthread python3-h5py libgl1 libxrender1 \
	libegl1 libegl-mesa0 python3-tqdm python3-meshio
PIP_PACKAGES := pyvista ezdxf svgelements
# OpenMPI refuses root without these; CI runs as root.
export OMPI_ALLOW_RUN_AS_ROOT := 1
export OMPI_ALLOW_RUN_AS_ROOT_CONFIRM := 1
export OMPI_MCA_rmaps_base_oversubscribe := 1
export MPLBACKEND := Agg
# Extra pytest arguments, e.g. make test PYTEST_ARGS='-x -k radial'.
PYTEST_ARGS ?=

.PHONY: all setup debian test demo bench clean

all: test

debian:
	@missing=""; for p in $(DEBIAN_PACKAGES); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "install ok installed" || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:$$missing"; \
	  $(SUDO) apt-get update -q && \
	  DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -q $$missing; \
	fi

$(VENV)/.installed: pyproject.toml | debian
	/usr/bin/python3 -m venv --system-site-packages $(VENV)
	/usr/bin/python3 -c "import numpy; print('numpy==' + numpy.__version__)" > $(VENV)/constraints.txt
	$(PY) -m pip install -q -c $(VENV)/constraints.txt $(PIP_PACKAGES)
	$(PY) -m pip install -q -c $(VENV)/constraints.txt --no-build-isolation --no-deps -e .
	$(PY) -c "import dolfinx, petsc4py, gmsh, pyvista, fem_hopper; print('environment ok: dolfinx', dolfinx.__version__)"
	touch $@

# Warm dolfinx's compiled-form cache for what `make demo` solves (P3 and the P4 error
# estimate, both laws) and for `fem-hopper converge` of the demo (P1-P3 on the cubic
# shared mesh): one coarse, single-mesh run and a two-level FE study of the demo scene
# into temporary folders (fem_hopper/warmup.py says why that covers the full runs).
# Redone when the forms or anything that builds them changes.
FORM_SOURCES := $(wildcard fem_hopper/fem/*.py) fem_hopper/materials.py fem_hopper/wall.py \
	fem_hopper/compat.py fem_hopper/warmup.py fem_hopper/study/runs.py \
	fem_hopper/study/measure.py demos/square_mn.toml
$(VENV)/.forms: $(VENV)/.installed $(FORM_SOURCES)
	@echo "compiling the FE forms of the demo (once; about a minute)"
	$(PY) -m fem_hopper.warmup demos/square_mn.toml
	touch $@

setup: debian $(VENV)/.installed $(VENV)/.forms

test: setup
	$(PY) -m pytest -q -p no:cacheprovider tests $(PYTEST_ARGS)

demo: setup
	$(VENV)/bin/fem-hopper run demos/square_mn.toml --out results/square

bench: setup
	for b in bench/bench_*.py; do $(PY) $$b || exit 1; done
	$(PY) tools/readme_accuracy.py   # the README's accuracy block from bench/results/converge.json

clean:
	rm -rf $(VENV) results .pytest_cache
