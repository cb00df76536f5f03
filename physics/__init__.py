"""Deterministic physics models of twinrig: pure and vectorised, no plotting.

The models compute on arrays and frames and touch no file. File access sits in a few modules
at the edges, each for a reason: :mod:`physics.numerics.files` (atomic writes and the output
rule, the one writer below every package), :mod:`physics.numerics.config_files`,
:mod:`physics.support.config` and :meth:`physics.numerics.space.ParameterSpace.from_toml`
(configuration files read into frozen objects before a model is built),
:mod:`physics.numerics.frames` (CSV cells read with errors naming line and column),
:mod:`physics.numerics.locks` (one run at a time on one output) and :mod:`physics.rig.raw_files`,
which reads and writes a test's raw CSV + JSON files: a virtual test writes the same format as a
measured one, so that the identification and the diagnosis read both through one reader.
"""
