"""The command layer: the ``musclesim`` command (:mod:`.cli`), the scenario runner (:mod:`.runner`),
the report builder (:mod:`musclesim.app.report`) and the fit command (:mod:`.fitcmd`).

Top of the layers ``app -> experiments -> {wrist, envs, render, executor} -> sim -> muscles``:
nothing in musclesim imports this package (the import contract in pyproject.toml says so).
"""
