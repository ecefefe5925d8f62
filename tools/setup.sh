#!/usr/bin/env bash
# Installs the Debian 12 packages neurotile builds, tests and runs with. Idempotent: packages that
# are already installed are left as they are. Uses sudo when not run as root.
set -euo pipefail

packages=(
  cmake g++ make pkg-config
  libeigen3-dev libfmt-dev nlohmann-json3-dev libcli11-dev libpng-dev zlib1g-dev
  libflatbuffers-dev flatbuffers-compiler libmetis-dev libzip-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libhdf5-dev  # the NIR reader (compiler/frontend/nir_file.cpp)
  python3 python3-numpy python3-torch
  python3-h5py  # tests/nir/nir_corpus.py writes the NIR test files
  libopenblas0-pthread  # an optimised BLAS for python3-torch (Debian's default is the reference one)
  libblas3  # the reference BLAS, which the torch twin's msign keeps (models/torch/reference_blas.py)
  chromium  # the view test renders its SVG headless
  clang-14 libclang-rt-14-dev  # the libFuzzer build (build-fuzz, tools/fuzz.sh, docs/reliability.md)
  time  # /usr/bin/time: bench/run.sh's CPU and peak memory (its --quick test runs in ctest)
  libopenmpi-dev openmpi-bin  # `mpirun -n N neurotile sweep` (docs/sweep-mpi.md); CMake's NEUROTILE_MPI
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages already installed"
  exit 0
fi

sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
echo "setup: installing ${missing[*]}"
$sudo apt-get update -qq
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
