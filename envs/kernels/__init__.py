"""Compiled kernels of the control tick (numba), each bound bit for bit to its readable form.

The tick's stages are a few hundred small numpy and Python-float operations; their interpreter
overhead, not their arithmetic, is most of the tick's own cost. The kernels run the same
arithmetic compiled and give the same bits as the readable forms they stand in for, so the
episode records do not change with them (``tests/test_kernels.py`` binds each kernel to its
readable form on random and on recorded inputs, and whole episodes tick for tick):

- the same IEEE operations in the same order as the readable Python: numba compiles without
  fast-math, so nothing is reassociated or contracted into fused multiply-adds;
- numpy's matrix products by numpy's own OpenBLAS entry points, called as numpy's ``matmul``
  calls them for the same layouts (:mod:`~envs.kernels.native`);
- numpy's reductions in numpy's order: ``x.sum(axis=1)`` by numpy's pairwise summation, an
  ``einsum`` contraction as a sum from zero in index order;
- MuJoCo's functions by libmujoco's C entry points on the model's and data's own structures;
- CPython's own ``math.hypot``, ``x ** 2`` and 3.11's float ``sum`` where they are not the C
  library's (:mod:`~envs.kernels.scalars`; the kernels are off on 3.12+).

What is where (each module names the readable form it compiles):

- :mod:`~envs.kernels.runtime`: whether the kernels run (:func:`enabled`, :func:`disabled`,
  :func:`available`, ``BIPED_KERNELS=0``), the C libraries, ``jit`` and its on-disk cache;
- :mod:`~envs.kernels.layouts`: every settings vector and result buffer that crosses into or
  out of a kernel, declared once by field name (the packers and the kernels both read it);
- :mod:`~envs.kernels.native`: numpy's BLAS products and libmujoco's functions;
- :mod:`~envs.kernels.scalars`: CPython's ``hypot`` and ``x ** 2``, the SO(3) exponential;
- :mod:`~envs.kernels.sensors`: the hardware models (``Sensing.sample_codes``);
- :mod:`~envs.kernels.filters`: the F1/I1 low-pass step;
- :mod:`~envs.kernels.attitude`: the attitude tick, SPEC I1-I8 with the online bias;
- :mod:`~envs.kernels.fts`: one foot sensor's F1-F3 and F5;
- :mod:`~envs.kernels.kinematics`: the leg IK and FK;
- :mod:`~envs.kernels.sensing`: the whole estimation stage (``Sensing.estimate``: attitude,
  both feet, the frame changes);
- :mod:`~envs.kernels.correction`: the paper's correction, D1-D9 with the time law and S1-S2
  (``CorrectionStage`` in paper and hybrid mode);
- :mod:`~envs.kernels.whole_body`: foot targets with ΔS, the CoM fixed point, the servo
  feed-forward (``envs/whole_body.py``);
- :mod:`~envs.kernels.physics`: the servo targets and the truth record's copies;
- :mod:`~envs.kernels.truth`: the truth record's contact wrenches.

State: a kernel works on the estimators' and correctors' *public* tick states
(``AttitudeEstimator.state``, ``FootSensorProcessor.state``, ``LmnCorrector.state``,
``AttitudeStabiliser.state``: dataclasses of arrays, live and written in place by either
path), their settings packed from their public configurations; never on a private attribute.
A kernel that meets an input its readable form raises on changes nothing and says so, and the
caller runs the readable form, which raises its error.

``estimation/`` and ``correction/`` stay pure numpy: the SPEC formulas are implemented,
readably, there; a kernel here is their compiled copy, bound to them by the tests. Optional by
design: without numba the loop runs the readable paths, which give the same bits; the kernels
are an accelerator, never the only implementation of a formula.
"""

from envs.kernels.runtime import available, disabled, enabled

__all__ = ["available", "disabled", "enabled"]
