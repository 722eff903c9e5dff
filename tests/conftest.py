import os

# OpenMPI refuses to start as root without these (CI runs as root); tests that spawn
# mpirun inherit them.
os.environ.setdefault("OMPI_ALLOW_RUN_AS_ROOT", "1")
os.environ.setdefault("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
os.environ.setdefault("OMPI_MCA_rmaps_base_oversubscribe", "1")
os.environ.setdefault("MPLBACKEND", "Agg")
