#!/usr/bin/env bash
# Install lamina's build dependencies from Debian 12 packages (run as root).
# With --test, also what the test suite needs.
set -euo pipefail
# Open MPI (libopenmpi-dev, and mpirun from openmpi-bin): lamina on several
# processes (docs/parallel.md); the build still works without it (-DLAMINA_MPI=OFF).
packages=(g++ cmake ninja-build git pkg-config libtomlplusplus-dev libcli11-dev libfmt-dev nlohmann-json3-dev libcairo2-dev libhdf5-dev
          libopenmpi-dev openmpi-bin)
if [[ "${1:-}" == "--test" ]]; then
  # chromium opens report.html and pvpython (python3-paraview, with paraview)
  # runs view.py, in Xvfb (xvfb): tests/unit/test_report.cpp, docs/testing.md.
  # python3-paraview also brings the Python `vtk` module that reads the VTK
  # frames back (tests/unit/test_vtk_writer.cpp); Debian 12's python3-vtk9
  # conflicts with it, so it is not installed beside it.
  packages+=(libgtest-dev libbenchmark-dev python3-meshio python3-h5py clang clang-format clang-tidy
             chromium paraview python3-paraview xvfb)
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${packages[@]}" >/dev/null
echo "installed: ${packages[*]}"
