"""The compiled extensions (orchestrator/_kernel.c, the stepping kernel; orchestrator/_rowtext.c,
recorded rows as text); everything else is in pyproject.toml.

optional=True: on a machine without a C compiler the install still succeeds and dobsim runs
with its Python kernel and the reference text formatting."""
from setuptools import Extension, setup

setup(ext_modules=[Extension("dobsim.orchestrator._kernel", ["orchestrator/_kernel.c"], depends=["orchestrator/_me.c"],
                             extra_compile_args=["-O2", "-ffp-contract=off"], optional=True),
                   Extension("dobsim.orchestrator._rowtext", ["orchestrator/_rowtext.c"], depends=["orchestrator/_ryu.h"],
                             extra_compile_args=["-O2"], optional=True)])
