"""``pip install`` gives a working library: the package goes into a fresh virtual environment,
where ``import hosekit``, ``gymnasium.make("hosekit/HoseDeploy-v0")`` and the runner work, the
runner finds the notebooks of a checkout and says clearly when there are none, and no cache is
written inside site-packages.

To keep CI fast the package is installed with ``--no-deps`` and the environment reuses the
test environment's packages (one ``.pth`` line pointing at its site-packages, which does not
run that environment's own ``.pth`` files, so its editable hosekit stays out of sight); the
build itself (setuptools, from pip's cache or index) takes a few seconds. Marked ``install``:
``pytest -m "not install"`` skips it.
"""

import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

from hosekit import REPO_ROOT

PACKAGE_FILES = ("pyproject.toml", "README.md", "LICENSE")


def _copy_source(target: Path, with_notebooks: bool) -> Path:
    target.mkdir(parents=True)
    for name in PACKAGE_FILES:
        shutil.copy(REPO_ROOT / name, target / name)
    shutil.copytree(REPO_ROOT / "hosekit", target / "hosekit",
                    ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
    if with_notebooks:
        shutil.copytree(REPO_ROOT / "notebooks", target / "notebooks")
    return target


@pytest.fixture(scope="module")
def fresh_env(tmp_path_factory):
    """``(python of a fresh venv with hosekit installed from a copy of the sources, a clean
    environment for its processes, the temporary root)``."""
    root = tmp_path_factory.mktemp("install")
    source = _copy_source(root / "source", with_notebooks=False)
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(root / "venv")],
                   check=True)
    python = root / "venv" / "bin" / "python"
    purelib = subprocess.run([str(python), "-c", "import sysconfig; "
                              "print(sysconfig.get_paths()['purelib'])"], check=True,
                             capture_output=True, text=True).stdout.strip()
    Path(purelib, "_test_environment.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("HOSEKIT_", "PYTHON", "NUMBA_CACHE"))}
    env["XDG_CACHE_HOME"] = str(root / "user-cache")
    subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install",
                    "--quiet", "--no-deps", str(source)], check=True, env=env)
    return python, env, root, Path(purelib)


def _run(fresh_env, code_or_args, cwd):
    python, env, *_ = fresh_env
    args = ["-c", code_or_args] if isinstance(code_or_args, str) else code_or_args
    return subprocess.run([str(python), *args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=300)


@pytest.mark.install
def test_installed_package_imports_and_makes_the_environment(fresh_env, tmp_path):
    *_, site = fresh_env
    done = _run(fresh_env, "import gymnasium, hosekit\n"
                "from hosekit.sweeps import cache_folder\n"
                "env = gymnasium.make('hosekit/HoseDeploy-v0')\n"
                "obs, info = env.reset(seed=0)\n"
                "env.step(0)\n"
                "print(hosekit.__file__)\nprint(cache_folder())", tmp_path)
    assert done.returncode == 0, done.stderr
    module, cache = done.stdout.split()
    assert Path(module).is_relative_to(site)  # the installed copy, not the checkout
    assert not Path(cache).is_relative_to(site.parent.parent.parent)  # never in the venv
    assert Path(cache).is_relative_to(fresh_env[2] / "user-cache")
    assert not list(site.glob("build")) and not (site / "hosekit" / "build").exists()


@pytest.mark.install
def test_installed_runner_says_where_the_notebooks_are(fresh_env, tmp_path):
    done = _run(fresh_env, ["-m", "hosekit.run", "--list"], tmp_path)
    assert done.returncode == 2
    assert "installed package" in done.stderr and "--notebook-dir" in done.stderr


@pytest.mark.install
def test_installed_runner_finds_the_notebooks_of_a_checkout(fresh_env, tmp_path):
    checkout = _copy_source(tmp_path / "checkout", with_notebooks=True)
    done = _run(fresh_env, ["-m", "hosekit.run", "--list"], checkout)
    assert done.returncode == 0, done.stderr
    listed = [line.split(":")[0] for line in done.stdout.splitlines()]
    assert listed == sorted(p.stem for p in (REPO_ROOT / "notebooks").glob("ch*.ipynb"))
    assert "seed=0" in done.stdout
