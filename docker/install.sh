#!/usr/bin/env bash
# The install steps of the image (docker/Dockerfile); CI (.ci/run) runs this same script.
# Debian packages for offscreen rendering (and Chromium where the tests need it), then the
# venv: the CPU build of torch (override TORCH_SPEC / PIP_TORCH_ARGS), the project, myo-sim.
set -euo pipefail
cd "$(dirname "$0")/.."
make system-deps ${SYSTEM_PACKAGES:+SYSTEM_PACKAGES="$SYSTEM_PACKAGES"}
make venv ${VENV:+VENV="$VENV"}
