"""Experiment protocols (thesis Exp 1a/1b/1c; later Exp 2, 3 and the wrist) and their registry.

Each protocol module reads its numbers from ``scenarios/<name>.toml`` (validated by :mod:`.config`);
:mod:`.registry` maps scenario names to protocol modules explicitly. See :mod:`.protocol` for the
interface a protocol module implements.
"""
