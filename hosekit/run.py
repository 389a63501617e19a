"""Execute the suite's notebooks with papermill: ``python -m hosekit.run``.

Every notebook declares, in its cell tagged ``parameters``, at least ``profile``,
``figures_dir``, ``data_dir`` and ``seed``. The runner executes the chosen notebooks at one
profile, writes the executed copies to ``build/notebooks/`` (outside version control), and on a
failing notebook names it and goes on with the others, exiting non-zero at the end.

Examples
--------
``python -m hosekit.run`` (every notebook, profile ``quick``, outputs in ``figures/``, ``data/``)
``python -m hosekit.run ch2_hose_model --profile smoke --out /tmp/x -p seed=3``
"""

from __future__ import annotations

import argparse
import ast
import sys
import time
from pathlib import Path

from hosekit import PROFILES, check_profile
from hosekit.report import REPO_ROOT, update_readme

NOTEBOOK_DIR = REPO_ROOT / "notebooks"
BUILD_DIR = REPO_ROOT / "build" / "notebooks"


def list_notebooks() -> list[str]:
    """Names (file stems) of the suite's notebooks, in chapter order."""
    return sorted(p.stem for p in NOTEBOOK_DIR.glob("ch*.ipynb"))


def parse_parameter(text: str) -> tuple[str, object]:
    """Parse ``name=value`` where value is a Python literal (bare words are strings)."""
    name, sep, raw = text.partition("=")
    if not sep or not name.isidentifier():
        raise ValueError(f"parameter must look like name=value, got {text!r}")
    try:
        value = ast.literal_eval(raw)
    except (ValueError, SyntaxError):
        value = raw
    return name, value


def declared_parameters(notebook: Path) -> set[str]:
    """Names declared in the notebook's ``parameters`` cell."""
    import papermill

    return set(papermill.inspect_notebook(str(notebook)))


def execute(name: str, profile: str, figures_dir: Path, data_dir: Path,
            extra: dict | None = None, build_dir: Path = BUILD_DIR, progress: bool = True) -> Path:
    """Execute one notebook at ``profile``; return the executed copy's path.

    Raises ``ValueError`` for an unknown notebook or profile, or for a parameter the notebook
    does not declare, before anything runs; papermill's ``PapermillExecutionError`` on failure.
    """
    import papermill

    check_profile(profile)
    notebook = NOTEBOOK_DIR / f"{name}.ipynb"
    if not notebook.exists():
        raise ValueError(f"unknown notebook {name!r}; known: {', '.join(list_notebooks())}")
    params = {"profile": profile, "figures_dir": str(Path(figures_dir).resolve()),
              "data_dir": str(Path(data_dir).resolve()), **(extra or {})}
    unknown = set(params) - declared_parameters(notebook)
    if unknown:
        raise ValueError(f"notebook {name!r} does not declare parameter(s) {sorted(unknown)}")
    build_dir = Path(build_dir)
    build_dir.mkdir(parents=True, exist_ok=True)
    out = build_dir / f"{name}.{profile}.ipynb"
    papermill.execute_notebook(str(notebook), str(out), parameters=params,
                               cwd=str(NOTEBOOK_DIR), kernel_name="python3",
                               progress_bar=progress)
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m hosekit.run", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("notebooks", nargs="*", help="notebook names (default: all)")
    parser.add_argument("--profile", default="quick", help=f"one of {PROFILES}")
    parser.add_argument("--out", type=Path, default=None,
                        help="folder holding figures/ and data/ (default: the repository)")
    parser.add_argument("-p", "--param", action="append", default=[],
                        help="extra notebook parameter name=value (repeatable)")
    args = parser.parse_args(argv)

    try:
        check_profile(args.profile)
        names = args.notebooks or list_notebooks()
        unknown = [n for n in names if n not in list_notebooks()]
        if unknown:
            raise ValueError(f"unknown notebook(s) {unknown}; known: {list_notebooks()}")
        extra = dict(parse_parameter(p) for p in args.param)
    except ValueError as error:
        parser.error(str(error))

    root = args.out if args.out is not None else REPO_ROOT
    figures_dir, data_dir = Path(root) / "figures", Path(root) / "data"
    failures = []
    for name in names:
        start = time.perf_counter()
        print(f"[hosekit.run] {name} (profile={args.profile}) ...", flush=True)
        try:
            out = execute(name, args.profile, figures_dir, data_dir, extra)
        except Exception as error:  # report and go on with the others
            failures.append(name)
            print(f"[hosekit.run] FAILED {name} with parameters {extra}: "
                  f"{type(error).__name__}: {error}", file=sys.stderr, flush=True)
            continue
        print(f"[hosekit.run] {name} done in {time.perf_counter() - start:.0f} s -> {out}")
    if args.out is None:
        update_readme(data_dir=data_dir)
    if failures:
        print(f"[hosekit.run] {len(failures)} notebook(s) failed: {failures}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
