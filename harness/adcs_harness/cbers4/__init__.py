"""Reproduction of the CBERS-4 thesis [000]: Euler 3-1-3 model with three wheels, linearization, stability,
transfer matrix, transition matrices, responses and Bode diagrams (docs/cbers4.md).

Modules: ``params`` (the thesis's parameters and inputs), ``symbols`` (shared sympy symbols and helpers),
``model_published`` (literal transcription of the thesis's Mathematica/Scilab code),
``model_first_principles`` (sympy derivation from [000 5.37, 5.38]), ``attitude`` (quaternion/DCM
integration without Euler singularity), ``linear`` (charpoly, poles, Routh, transfer matrix, Phi/Gamma, Bode),
``printed`` (the thesis's printed numbers, transcribed data), ``simcompare`` (the C++ open-loop sim),
``analysis`` (``run_analysis``: everything into analysis.json) and ``report`` (report.html).
"""

from typing import Any


def run_analysis(*args: Any, **kwargs: Any) -> Any:
    """Lazy entry point: see :func:`adcs_harness.cbers4.analysis.run_analysis`."""
    from .analysis import run_analysis as _run

    return _run(*args, **kwargs)

__all__ = ["run_analysis"]
