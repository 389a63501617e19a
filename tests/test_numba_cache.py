"""Numba's cache is kept per version of the library's sources, so a kernel compiled against an
older version of a kernel it calls (in another file) is never reused."""

import os
import subprocess
import sys

import hosekit

SHOW = "import os, hosekit; print(os.environ['NUMBA_CACHE_DIR'])"


def _cache_dir(env):
    return subprocess.run([sys.executable, "-c", SHOW], env=env, capture_output=True,
                          text=True, check=True).stdout.strip()


def test_the_cache_folder_is_named_by_the_code_digest():
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    folder = _cache_dir(env)
    assert folder.endswith(os.path.join("numba", hosekit.code_digest()))


def test_a_cache_folder_set_by_the_user_wins(tmp_path):
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    assert _cache_dir(env) == str(tmp_path)
