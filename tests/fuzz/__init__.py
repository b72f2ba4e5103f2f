"""geoml-math's own fuzz suite (docs/fuzzing.rst).

``python -m tests.fuzz --seed S --n N`` (``--quick``: a few hundred inputs,
run by ``tests/test_fuzz.py``; ``--long``: 5,000 or more, by hand).

* :mod:`tests.fuzz.core`: outcomes, the per-input watchdog, the checks;
* :mod:`tests.fuzz.arrays`: Hypothesis strategies over the array API;
* :mod:`tests.fuzz.files`: mutated and hostile files for the readers and
  the command;
* :mod:`tests.fuzz.faults`: killed writes and odd output paths;
* :mod:`tests.fuzz.run`: the workers, their supervision, the summary table.
"""
