#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Installs what PARMG needs on Debian 12, idempotently: Debian packages that are missing and,
# with --test, the Python virtual environment (.venv) for the third-party cross-checks, and
# with --cross, the aarch64 cross compiler and qemu-user for the cross-compiled SDK build (CI), and
# with --fuzz, clang 14, its sanitizer runtimes and libFuzzer for the fuzz preset (tests/fuzz; llvm-14 symbolizes reports).
# Usage: tools/setup.sh [--test] [--cross] [--fuzz]
set -euo pipefail
cd "$(dirname "$0")/.."

want_test_venv=0
want_cross=0
want_fuzz=0
for arg in "$@"; do
  case "$arg" in
    --test) want_test_venv=1 ;;
    --cross) want_cross=1 ;;
    --fuzz) want_fuzz=1 ;;
    -h|--help) sed -n '3,7p' "$0"; exit 0 ;;
    *) echo "setup.sh: unknown option '$arg' (try --help)" >&2; exit 2 ;;
  esac
done

# Build tools and libraries. PCL's CMake config drags in VTK, which needs MPI's C bindings.
# gnuplot-nox draws `parmg study`'s plots.
packages=(
  build-essential cmake ninja-build pkg-config ccache clang-format
  libeigen3-dev libpcl-dev mpi-default-dev liboctomap-dev libmrpt-dev libopencv-dev libdeflate-dev
  libyaml-cpp-dev libcli11-dev nlohmann-json3-dev libfmt-dev
  googletest libgtest-dev catch2
  python3 python3-venv
  gnuplot-nox
)
[ $want_cross -eq 0 ] || packages+=(g++-aarch64-linux-gnu qemu-user)
# libclang-rt-14-dev holds clang's ASan, UBSan and libFuzzer runtimes: only a Recommends of
# clang-14's packages, which --no-install-recommends below leaves out.
[ $want_fuzz -eq 0 ] || packages+=(clang-14 libclang-rt-14-dev libfuzzer-14-dev llvm-14)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${#missing[@]} Debian package(s): ${missing[*]}"
  sudo_cmd=()
  [ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
  "${sudo_cmd[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "setup: all ${#packages[@]} Debian packages present"
fi

if [ $want_test_venv -eq 1 ]; then
  # Test-only Python readers: the official nuScenes devkit is the reference reader of the format.
  venv=.venv
  requirements=tools/requirements-test.txt
  nodeps=tools/requirements-test-nodeps.txt  # installed without their declared dependencies
  stamp="$venv/.parmg-requirements"
  if [ ! -x "$venv/bin/python" ]; then
    echo "setup: creating $venv"
    python3 -m venv "$venv"
  fi
  if ! cat "$requirements" "$nodeps" | cmp -s - "$stamp"; then
    echo "setup: installing test requirements into $venv"
    "$venv/bin/pip" install -q --disable-pip-version-check -r "$requirements"
    "$venv/bin/pip" install -q --disable-pip-version-check --no-deps -r "$nodeps"
    cat "$requirements" "$nodeps" >"$stamp"
  else
    echo "setup: $venv up to date"
  fi
fi
