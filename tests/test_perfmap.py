"""bench/_perfmap.py names numba's compiled code for perf: its ELF reader and its demangler."""

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
_spec = importlib.util.spec_from_file_location("_perfmap", ROOT / "bench" / "_perfmap.py")
perfmap = importlib.util.module_from_spec(_spec)
sys.modules["_perfmap"] = perfmap
_spec.loader.exec_module(perfmap)


def test_short_name_demangles_numba_names_of_musclesim_only():
    sym = ("_ZN9musclesim7muscles16huxley_transport13_special_cellB4v112B40c8tJTIeFIjxB2IKSgI4CrvSCKg1MMVC_2fAwA_"
           "3dE8UniTupleIdLi13EE5ArrayIdLi1E1C7mutable7alignedExddddxd")
    assert perfmap.short_name(sym) == "muscles.huxley_transport._special_cell"
    assert perfmap.short_name("cfunc._ZN9musclesim3sim11plugin_step8_computeB2v9B52c8tJTIeFIjxB2E7void_2a") == \
        "cfunc sim.plugin_step._compute"
    assert perfmap.short_name("_ZN5numba2np8arrayobj11impl_carrayB2v2E") is None
    assert perfmap.short_name("mj_step") is None


def test_elf_functions_reads_the_cached_kernels():
    from musclesim.muscles import create

    m = create("hill_expanded")  # loads (or compiles and caches) the Hill kernels
    m.step(m.initial_state(0.32, 0.5), 0.3201, 0.01, 0.5, 2.5e-4)
    names = [perfmap.short_name(n) for obj in perfmap.cached_objects() for n, size in perfmap.elf_functions(obj)
             if size > 0]
    assert "muscles.hill.hill_step" in names
    assert "muscles.hill._hill_root" in names


def test_elf_functions_refuses_other_data():
    with pytest.raises(ValueError):
        perfmap.elf_functions(np.zeros(64, dtype=np.uint8).tobytes())
