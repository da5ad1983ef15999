# SPDX-License-Identifier: MIT
"""Runs the Python module's tests with pytest; exits 77 (ctest: skipped) with the reason when
pytest or NumPy/h5py are missing (scripts/setup.sh installs them)."""
import sys

try:
    import h5py  # noqa: F401
    import numpy  # noqa: F401
    import pytest
except ImportError as e:
    print(f"skipped: {e.name} is not installed (scripts/setup.sh installs python3-pytest, python3-numpy, python3-h5py)")
    sys.exit(77)
sys.exit(pytest.main(["-q", "-p", "no:cacheprovider", *sys.argv[1:]]))
