"""The study layer: what reproduces the paper's figures on top of the core library.

The results tree (``results_tree``: ``<results>/<scale>/<profile>/<task>/<method>/seed_<k>``),
sweeps over it (``sweep``: local processes or Ray), the point-mass study (``pointmass``), the
reports (``reproduction``: the paper's acceptance table; ``stats``), the figures and their
notebook runner (``plotting``, ``figures``), recomputing a stored run (``reproduce``), and whether a
stored run is today's computation (``staleness``), which the canonical recompute (``canonical``)
acts on.

It imports the core (``goalgan_core.envs``, ``learner``, ``goals``, ``experiment``, ``results``,
...); the core never imports it (tests/test_packaging.py checks).
"""
