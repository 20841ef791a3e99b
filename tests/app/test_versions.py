"""The service's reuse key for computed points follows the physics code, C kernel included."""

from __future__ import annotations

from importlib import resources

from app.store.versions import input_hash, physics_code_version
from sim.provenance import _walk, code_version


def test_the_reuse_key_is_the_provenance_code_version_of_every_result():
    # one definition: a stored result's provenance names the code that the key was made from
    assert physics_code_version().startswith(f"sim-{code_version()}+pybullet-")


def test_the_code_version_covers_the_c_kernel_and_the_package_data():
    names = {entry.name for entry in _walk(resources.files("sim"))}
    assert {"_kernel.c", "model.py", "geometry.json", "parts.csv"} <= names, sorted(names)


def test_a_different_code_version_gives_a_different_key():
    spec = {"scenario": "tilt", "stiffness_ratio": 1.0}
    assert input_hash("threshold", spec, "a") != input_hash("threshold", spec, "b")
    assert input_hash("threshold", spec, "a") == input_hash("threshold", dict(spec), "a")
