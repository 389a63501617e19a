"""The numba warm-up the runner starts on an empty cache: it knows when the cache is empty, and
every one of its tiny jobs runs (a job that failed would leave its kernels to the notebooks);
a call that must compile says so once, and the notice can be silenced."""

import subprocess
import sys

from hosekit import warmup
from hosekit.run import warmup_references


def test_the_cache_is_cold_until_a_kernel_is_stored(tmp_path, monkeypatch):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "numba"))
    assert warmup.cache_is_cold()
    (tmp_path / "numba").mkdir()
    assert warmup.cache_is_cold()
    (tmp_path / "numba" / "kernel.py.nbi").write_bytes(b"")
    assert not warmup.cache_is_cold()


def test_every_warm_up_job_runs():
    references = warmup_references()
    names = [name for name, _, _ in warmup.workloads(references)]
    done = warmup.warm(references)
    assert [name for name, _ in done] == names
    assert len(names) == 6 and all(seconds >= 0 for _, seconds in done)


COMPILE_A_KERNEL = """
import logging, numba, hosekit
logging.getLogger("hosekit.compile").setLevel(logging.{level})
import types
module = types.ModuleType("hosekit._probe")
exec("import numba\\n@numba.njit\\ndef f(x):\\n    return x + 1\\n", module.__dict__)
module.f(1); module.f(2.0)
"""


def _compile_in_a_fresh_process(tmp_path, level="WARNING", **env):
    import os

    result = subprocess.run([sys.executable, "-c", COMPILE_A_KERNEL.format(level=level)],
                            capture_output=True, text=True, check=True,
                            env={**os.environ, "NUMBA_CACHE_DIR": str(tmp_path), **env})
    return result.stderr


def test_a_call_that_compiles_says_so_once(tmp_path):
    said = _compile_in_a_fresh_process(tmp_path)
    assert said.count("hosekit: compiling") == 1, said
    assert "setLevel(logging.ERROR)" in said


def test_the_compile_notice_can_be_silenced(tmp_path):
    assert "compiling" not in _compile_in_a_fresh_process(tmp_path, level="ERROR")
    assert "compiling" not in _compile_in_a_fresh_process(
        tmp_path, **{warmup.NOTICE_ENV: "0"})

