"""The optional C kernel of the force elements (sim/_kernel.c), the one build step that
pyproject.toml cannot state without setuptools' experimental `ext-modules` table (which warned on
every install). Everything else is in pyproject.toml. Without a C compiler the build skips the
kernel (optional) and the model runs its Python force code, bit for bit the same."""

from setuptools import Extension, setup

setup(
    ext_modules=[
        Extension(
            "sim._kernel",
            sources=["sim/_kernel.c"],
            # no fused multiply-add and no fast-math, so the kernel's floating point is the
            # Python path's to the bit (tests/sim/test_kernel.py)
            extra_compile_args=["-O2", "-ffp-contract=off", "-fno-fast-math"],
            optional=True,
        )
    ]
)
