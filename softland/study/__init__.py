"""The study runner's parts; ``python -m softland.experiments`` is its CLI.

- :mod:`softland.study.config`: the study YAML and its plan, one spec per (trial, seed);
- :mod:`softland.study.trial`: one trial trained, evaluated and recorded;
- :mod:`softland.study.records`: a finished trial's committed record, checked against its inputs;
- :mod:`softland.study.executors`: many trials at once, in local processes or as Ray tasks.
"""
