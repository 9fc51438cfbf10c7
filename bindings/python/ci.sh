#!/usr/bin/env bash
# CI of the Python package: a virtual environment of its own under target/, the package built and
# installed by pip (maturin from PyPI in pip's isolated build), then the pytest suite.
# Runs from the repository root; the root crate's release build (done before) is reused where
# cargo allows.
set -euo pipefail
cd "$(dirname "$0")/../.."
venv=target/ci-venv
python3 -m venv "$venv"
"$venv/bin/pip" install --quiet --upgrade pip
"$venv/bin/pip" install --quiet maturin numpy pytest scipy
echo "== pip install ./bindings/python"
"$venv/bin/pip" install --quiet ./bindings/python
echo "== pytest bindings/python/tests"
# Run from outside the source tree so that the installed package, not python/mcverify, is tested.
cd target
"../$venv/bin/python" -m pytest -q -p no:cacheprovider ../bindings/python/tests
echo "== pytest scripts/tests (the Mitsuba reference script's guards, without Mitsuba)"
"../$venv/bin/python" -m pytest -q -p no:cacheprovider ../scripts/tests
