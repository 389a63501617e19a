"""Execute the suite's notebooks with papermill: ``python -m hosekit.run``.

Every notebook declares, in its cell tagged ``parameters``, at least ``profile``,
``figures_dir``, ``data_dir`` and ``seed``. The runner checks every chosen notebook and every
parameter before it starts anything, then executes the notebooks one after another at one
profile, writes the executed copies to ``build/notebooks/`` (outside version control), and on a
failing notebook names it, the failing cell and the parameters, goes on with the others, and
exits non-zero at the end.

Extra parameters come from ``-p name=value`` (a Python literal; a bare word is a string) and from
a YAML file given with ``--params``. In the file, top-level keys are parameters for every chosen
notebook, and a key naming a notebook holds a mapping of parameters for that notebook only;
``-p`` overrides the file, a notebook's own section overrides the file's common keys::

    seed: 3
    ch5_single_robot:
      n_seeds: 10

A parameter a notebook does not declare, or a value whose type does not match the declared
default (a string for a float, say), is an error.

The notebooks are those of the checkout in use (``notebooks/`` beside ``pyproject.toml``: the
checkout of an editable install, or the current directory), else ``--notebook-dir`` or
``$HOSEKIT_NOTEBOOK_DIR``; an installed package carries no notebooks, and the runner says so.
Outputs go to the checkout's ``figures/`` and ``data/`` (whose README replication block is then
rewritten), or under ``--out``; a ``smoke`` run is refused there (it would overwrite the
committed quick and full results): give it ``--out``. Progress bars inside the notebooks are
off (``HOSEKIT_PROGRESS=0``, and ``show_progress=False`` for a notebook that declares it) unless
``--show-output`` or ``-p show_progress=True``; the notebooks' widgets show a static frame
(``HOSEKIT_WIDGETS=0``, :func:`hosekit.report.show_widgets`). The runner's own bar over the
notebook runs, with an ETA from ``--estimate``'s per-run times (:class:`RunBar`; a few seconds
of timed samples before the first run), is drawn where :func:`hosekit.report.show_progress`
says bars are wanted (a terminal, unless ``HOSEKIT_PROGRESS=0``).

Sweeps inside the notebooks run on local processes unless ``--scheduler`` (or the environment
variable ``HOSEKIT_SCHEDULER``) names a Dask scheduler; see :mod:`hosekit.sweeps`.

Examples
--------
``python -m hosekit.run`` (every notebook, profile ``quick``, outputs in ``figures/``, ``data/``)
``python -m hosekit.run ch2_hose_model --profile smoke --out /tmp/x -p seed=3``
``python -m hosekit.run --profile full --params grid.yaml --scheduler tcp://10.0.0.5:8786``
"""

from __future__ import annotations

import argparse
import ast
import contextlib
import os
import sys
import time
from pathlib import Path

from hosekit import PROFILES, check_profile
from hosekit.report import (
    PROGRESS_ENV,
    WIDGETS_ENV,
    check_output_folders,
    show_progress,
    update_readme,
)
from hosekit.sweeps import CACHE_ENV, SCHEDULER_ENV, WORKERS_ENV, checkout_root
from hosekit.warmup import NOTICE_ENV, WARMUP_ENV

CHECKOUT = checkout_root()
"""The checkout in use (see :func:`hosekit.sweeps.checkout_root`), ``None`` for an installed
package run outside one."""
BUILD_DIR = Path(CHECKOUT or Path.cwd()) / "build" / "notebooks"
NOTEBOOK_DIR_ENV = "HOSEKIT_NOTEBOOK_DIR"
DASK_WORKERS = 32
"""Dask workers ``--estimate`` assumes unless ``--dask-workers`` says (our choice: a few
machines' cores)."""
RUNNER_PARAMETERS = ("profile", "figures_dir", "data_dir")
"""Set by the runner itself (``--profile``, ``--out``), never by ``-p`` or a YAML file."""


NO_NOTEBOOKS = ("no hosekit notebooks here: this hosekit is an installed package ({where}), "
                "which carries the library but not the notebooks. Run from a checkout "
                "(git clone, then `make figures` or `pip install -e .`), or point the runner "
                "at the notebooks with --notebook-dir DIR or $" + NOTEBOOK_DIR_ENV)


INSTALL_EXTRA = "`make deep` installs hosekit[deep], Stable-Baselines3 on CPU-only PyTorch"
"""How to install the optional extra a notebook's metadata ``hosekit.requires`` asks for."""


def notebook_folder(notebook_dir=None) -> Path:
    """The notebooks' folder: ``notebook_dir``, else ``$HOSEKIT_NOTEBOOK_DIR``, else
    ``notebooks/`` of the checkout. Raises ``ValueError`` saying so when there is none (an
    installed package run outside a checkout)."""
    chosen = notebook_dir or os.environ.get(NOTEBOOK_DIR_ENV)
    if chosen:
        return Path(chosen)
    if CHECKOUT is None:
        raise ValueError(NO_NOTEBOOKS.format(where=Path(__file__).resolve().parent))
    return CHECKOUT / "notebooks"


def list_notebooks(notebook_dir=None) -> list[str]:
    """Names (file stems) of the suite's notebooks, in chapter order."""
    return sorted(p.stem for p in notebook_folder(notebook_dir).glob("ch*.ipynb"))


def parse_parameter(text: str) -> tuple[str, object]:
    """Parse ``name=value`` where value is a Python literal (bare words are strings)."""
    name, sep, raw = text.partition("=")
    name = name.strip()
    if not sep or not name.isidentifier():
        raise ValueError(f"parameter must look like name=value, got {text!r}")
    try:
        value = ast.literal_eval(raw.strip())
    except (ValueError, SyntaxError):
        value = raw
    return name, value


def load_parameters(path, notebooks: list[str]) -> tuple[dict, dict[str, dict]]:
    """Read a YAML parameter file: ``(common parameters, {notebook: its parameters})``.

    ``notebooks`` are the names a section may carry. Raises ``ValueError`` naming the file for a
    missing or malformed file, a top level that is not a mapping, or a key that is not a name.
    """
    import yaml

    path = Path(path)
    try:
        text = path.read_text()
    except OSError as error:
        raise ValueError(f"cannot read parameter file {path}: {error.strerror}") from None
    try:
        content = yaml.safe_load(text)
    except yaml.YAMLError as error:
        raise ValueError(f"malformed YAML in parameter file {path}: {error}") from None
    if content is None:
        return {}, {}
    if not isinstance(content, dict):
        raise ValueError(f"parameter file {path} must hold a mapping of name: value, "
                         f"got a {type(content).__name__}")
    common, sections = {}, {}
    for key, value in content.items():
        if not isinstance(key, str) or not key.isidentifier():
            raise ValueError(f"parameter file {path}: {key!r} is not a parameter name")
        if key in notebooks:
            if not isinstance(value, dict) or not all(
                    isinstance(k, str) and k.isidentifier() for k in value):
                raise ValueError(f"parameter file {path}: the section for notebook {key!r} "
                                 f"must be a mapping of name: value")
            sections[key] = dict(value)
        else:
            common[key] = value
    return common, sections


def declared_parameters(notebook: Path) -> dict[str, dict]:
    """Parameters declared in the notebook's ``parameters`` cell, as papermill reports them
    (name -> ``{"default": source text, "inferred_type_name": ...}``)."""
    import papermill

    return dict(papermill.inspect_notebook(str(notebook)))


def _type_mismatch(value, default_source: str) -> str | None:
    """Why ``value`` cannot replace a default written as ``default_source``, or ``None``."""
    try:
        default = ast.literal_eval(default_source)
    except (ValueError, SyntaxError, TypeError):
        return None  # not a literal: nothing to compare with
    if default is None or value is None:
        return None
    numbers = (int, float)
    if isinstance(default, bool) or isinstance(value, bool):
        ok = isinstance(default, bool) and isinstance(value, bool)
    elif isinstance(default, float):
        ok = isinstance(value, numbers)
    elif isinstance(default, list | tuple):
        ok = isinstance(value, list | tuple)
    else:
        ok = isinstance(value, type(default))
    if ok:
        return None
    return (f"expects {type(default).__name__} (default {default_source}), got "
            f"{type(value).__name__} {value!r}")


def prepare(name: str, profile: str, figures_dir, data_dir, extra: dict | None = None,
            notebook_dir=None, progress_bars: bool = False) -> tuple[Path, dict]:
    """Check one notebook run without running anything; return ``(notebook path, parameters)``.

    A notebook that declares ``show_progress`` gets ``show_progress=progress_bars`` unless
    ``extra`` sets it: a batch run draws no progress bars.

    Raises ``ValueError`` for an unknown notebook or profile, a parameter the notebook does not
    declare, a runner parameter set through ``extra``, a value of the wrong type, or a
    ``smoke`` run into the repository's own folders (:func:`~hosekit.report.check_output_folders`).
    """
    check_profile(profile)
    check_output_folders(profile, Path(figures_dir), Path(data_dir))
    folder = notebook_folder(notebook_dir)
    notebook = folder / f"{name}.ipynb"
    if not notebook.exists():
        known = ", ".join(list_notebooks(folder)) or "none"
        raise ValueError(f"unknown notebook {name!r} in {folder}; known: {known}")
    extra = dict(extra or {})
    reserved = sorted(set(extra) & set(RUNNER_PARAMETERS))
    if reserved:
        raise ValueError(f"set {reserved} with --profile/--out (execute's arguments), "
                         f"not as extra parameters")
    params = {"profile": profile, "figures_dir": str(Path(figures_dir).resolve()),
              "data_dir": str(Path(data_dir).resolve()), **extra}
    declared = declared_parameters(notebook)
    unknown = sorted(set(params) - set(declared))
    if unknown:
        raise ValueError(f"notebook {name!r} does not declare parameter(s) {unknown}; "
                         f"it declares {sorted(declared)}")
    for key, value in extra.items():
        problem = _type_mismatch(value, declared[key].get("default", ""))
        if problem:
            raise ValueError(f"notebook {name!r}: parameter {key!r} {problem}")
    if "show_progress" in declared and "show_progress" not in extra:
        params["show_progress"] = bool(progress_bars)
    return notebook, params


@contextlib.contextmanager
def _environment(variables: dict[str, str] | None):
    """Set environment variables (inherited by the notebook's kernel) for the block's duration."""
    saved = {key: os.environ.get(key) for key in (variables or {})}
    os.environ.update(variables or {})
    try:
        yield
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


def execute(name: str, profile: str, figures_dir: Path, data_dir: Path,
            extra: dict | None = None, build_dir: Path = BUILD_DIR,
            progress: bool | None = None,
            notebook_dir=None, env: dict[str, str] | None = None,
            show_output: bool = False, label: str = "") -> Path:
    """Execute one notebook at ``profile``; return the executed copy's path.

    Raises ``ValueError`` (see :func:`prepare`) before anything runs; papermill's
    ``PapermillExecutionError`` (with ``cell_index``, ``ename``, ``evalue``) if a cell fails, in
    which case the executed copy, with the traceback, is still written. ``env`` holds
    environment variables for the kernel (e.g. ``HOSEKIT_SCHEDULER``); ``show_output`` copies
    the cells' output (a sweep's progress bar, say) to this process's stdout and stderr as they
    run. ``label`` names a variant in the executed copy's file name. ``progress`` draws
    papermill's bar over the cells (default: where :func:`hosekit.report.show_progress` says
    bars are wanted, a terminal; never into a log file). Progress bars inside the
    notebook are off (``HOSEKIT_PROGRESS=0``, see :func:`hosekit.report.show_progress`) unless
    ``show_output`` or ``env`` says otherwise, and its widgets show a static frame
    (``HOSEKIT_WIDGETS=0``, see :func:`hosekit.report.show_widgets`) unless ``env`` says
    otherwise.
    """
    import papermill

    notebook, params = prepare(name, profile, figures_dir, data_dir, extra, notebook_dir,
                               progress_bars=show_output)
    build_dir = Path(build_dir)
    build_dir.mkdir(parents=True, exist_ok=True)
    out = build_dir / _executed_name(name, label, profile)
    cell_bar = show_progress() if progress is None else progress
    env = {PROGRESS_ENV: "1" if show_output else "0", WIDGETS_ENV: "0", NOTICE_ENV: "0",
           **(env or {})}
    with _environment(env):
        papermill.execute_notebook(str(notebook), str(out), parameters=params,
                                   cwd=str(notebook.parent), kernel_name="python3",
                                   progress_bar=cell_bar, log_output=show_output,
                                   stdout_file=sys.stdout if show_output else None,
                                   stderr_file=sys.stderr if show_output else None,
                                   kernel_manager_class=_local_kernel_manager())
    return out


def _local_kernel_manager():
    """A kernel manager whose kernels talk over local IPC sockets rather than TCP: the kernel
    is on this machine, so nothing listens on a port (and the kernel does not warn that its
    TCP traffic is unencrypted). Each kernel's sockets get a path of their own in the
    temporary folder, so runs side by side never share one; they are removed at shutdown."""
    import tempfile
    import uuid

    from jupyter_client.manager import KernelManager

    class LocalKernelManager(KernelManager):
        def __init__(self, **kwargs):
            path = Path(tempfile.gettempdir()) / f"hosekit-kernel-{uuid.uuid4().hex}"
            super().__init__(transport="ipc", ip=str(path), **kwargs)

    return LocalKernelManager


def _executed_name(name: str, label: str, profile: str) -> str:
    return f"{name}.{label}.{profile}.ipynb" if label else f"{name}.{profile}.ipynb"


def describe_failure(name: str, error: Exception, params: dict, out: Path) -> str:
    """A failure report naming the notebook, the failing cell and the parameters, with the
    cell's lines around the one that raised (:func:`raising_line`) and the exception's last
    line."""
    from papermill.exceptions import PapermillExecutionError

    lines = [f"[hosekit.run] FAILED {name}"]
    if isinstance(error, PapermillExecutionError):
        source = (error.source or "").splitlines()
        lines.append(f"  cell {error.cell_index} of the executed copy "
                     f"(In [{error.exec_count}]) raised {error.ename}: {error.evalue}")
        lines += cell_excerpt(source, raising_line(error.traceback, error.exec_count))
        lines.append(f"  executed copy with the traceback: {out}")
    else:
        lines.append(f"  {type(error).__name__}: {error}")
    lines.append(f"  parameters: {params}")
    return "\n".join(lines)


_ANSI = "\x1b\\[[0-9;]*m"


def raising_line(traceback, exec_count) -> int | None:
    """The 1-based line of cell ``In [exec_count]`` that the traceback (IPython's, as
    papermill keeps it: a list of strings with terminal colours) passes through last, or
    ``None`` when it names none."""
    import re

    text = re.sub(_ANSI, "", "\n".join(traceback or []))
    found = re.findall(rf"Cell In\[{exec_count}\], line (\d+)", text)
    return int(found[-1]) if found else None


def cell_excerpt(source: list[str], line: int | None, around: int = 2) -> list[str]:
    """The report's lines of the cell: those within ``around`` of ``line`` (1-based, marked
    ``>``), else the cell's first non-blank lines."""
    if line is None or not 1 <= line <= len(source):
        shown = [text for text in source if text.strip()]
        excerpt = [f"  | {text}" for text in shown[:5]]
        if len(shown) > 5:
            excerpt.append(f"  | ... ({len(shown) - 5} more lines)")
        return excerpt
    first, last = max(1, line - around), min(len(source), line + around)
    return [f"  {'>' if k == line else '|'} {k:>3} {source[k - 1]}"
            for k in range(first, last + 1)]


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m hosekit.run", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("notebooks", nargs="*", help="notebook names (default: all)")
    parser.add_argument("--profile", default="quick", help=f"one of {PROFILES}")
    parser.add_argument("--out", type=Path, default=None,
                        help="folder holding figures/ and data/ (default: the checkout, "
                             "whose README replication block is then rewritten; the current "
                             "directory outside a checkout)")
    parser.add_argument("-p", "--param", action="append", default=[],
                        help="extra notebook parameter name=value (repeatable)")
    parser.add_argument("--params", type=Path, default=None, metavar="FILE.yaml",
                        help="YAML file of extra parameters (common and per-notebook)")
    parser.add_argument("--build", type=Path, default=BUILD_DIR,
                        help="folder for the executed notebooks (default: build/notebooks)")
    parser.add_argument("--notebook-dir", type=Path, default=None,
                        help=f"where the notebooks are (default: ${NOTEBOOK_DIR_ENV} or "
                             f"notebooks/ of the checkout)")
    parser.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                        help="Dask scheduler for the notebooks' sweeps (sets HOSEKIT_SCHEDULER)")
    parser.add_argument("--workers", type=int, default=None,
                        help="local worker processes per sweep (sets HOSEKIT_WORKERS)")
    parser.add_argument("--cache", type=Path, default=None,
                        help="sweep result cache folder (sets HOSEKIT_CACHE; default "
                             "build/cache of the checkout, else the user cache directory)")
    parser.add_argument("--jobs", type=int, default=None, metavar="N",
                        help=f"notebook runs at once (default ${JOBS_ENV}, else 2 on two or "
                             f"more cores: see default_jobs); each run's sweeps still use "
                             f"every core")
    parser.add_argument("--show-output", action="store_true",
                        help="copy the cells' output (sweep progress, prints) to the terminal")
    parser.add_argument("--warm-up", action="store_true",
                        help="compile the numba kernels the notebooks declare, once, and run "
                             "nothing else (make env does it)")
    parser.add_argument("--list", action="store_true",
                        help="list the notebooks and their parameters, run nothing")
    parser.add_argument("--estimate", action="store_true",
                        help="print what each notebook run costs (training and test episodes, "
                             "simulator steps, wall time on 1 core, on the local cores and on "
                             "--dask-workers workers) from a short timed sample; run nothing")
    parser.add_argument("--dask-workers", type=int, default=DASK_WORKERS, metavar="N",
                        help=f"Dask workers the estimate assumes (default {DASK_WORKERS}; one "
                             f"single-threaded worker per core, as fast as this machine's)")
    return parser


def notebook_metadata(notebook: Path) -> dict:
    """The notebook's metadata ``hosekit`` (its plan, warm-up, variants and requirements; empty
    if it declares none)."""
    import nbformat

    return nbformat.read(str(notebook), as_version=4).metadata.get("hosekit", {})


def missing_requirements(notebook: Path) -> list[str]:
    """The modules a notebook's metadata ``hosekit.requires`` names (an optional extra's, such
    as ``hosekit[deep]``'s ``torch`` and ``stable_baselines3``) that are not installed."""
    import importlib.util

    return [name for name in notebook_metadata(notebook).get("requires", [])
            if importlib.util.find_spec(name) is None]


def variants(notebook: Path) -> list[dict]:
    """The parameter sets ``make figures`` runs a notebook with: its metadata's
    ``hosekit.variants`` (for example both readings of chapter 5), else one empty set."""
    found = notebook_metadata(notebook).get("variants") or [{}]
    if not isinstance(found, list) or not all(isinstance(v, dict) for v in found):
        raise ValueError(f"{notebook.name}: metadata hosekit.variants must be a list of "
                         "parameter mappings")
    return found


def _plan(args) -> list[tuple[str, dict, dict]]:
    """Check everything the command line asks for; ``[(name, label, extra, all parameters)]``
    with one entry per variant of each notebook (a variant whose parameters the command line
    or the parameter file sets is run once, as they say)."""
    check_profile(args.profile)
    known = list_notebooks(args.notebook_dir)
    folder = notebook_folder(args.notebook_dir)
    if not known:
        raise ValueError(f"no notebooks found in {folder}")
    requested = list(args.notebooks or [])
    unknown = [n for n in requested if n not in known]
    if unknown:
        raise ValueError(f"unknown notebook(s) {unknown}; known: {known}")
    missing = {n: missing_requirements(folder / f"{n}.ipynb") for n in known}
    for name in requested:
        if missing[name]:
            raise ValueError(f"{name} needs {', '.join(missing[name])}, not installed: "
                             f"{INSTALL_EXTRA}")
    names = requested or [n for n in known if not missing[n]]
    if args.dask_workers < 1:
        raise ValueError(f"--dask-workers must be a positive integer, got {args.dask_workers}")
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers must be a positive integer, got {args.workers}")
    if args.jobs is not None and args.jobs < 1:
        raise ValueError(f"--jobs must be a positive integer, got {args.jobs}")
    if args.scheduler is not None and ":" not in args.scheduler:
        raise ValueError(f"--scheduler must be an address like tcp://host:8786, "
                         f"got {args.scheduler!r}")
    if args.jobs is None:
        default_jobs()  # a malformed $HOSEKIT_JOBS stops the run here
    common, sections = ({}, {}) if args.params is None else load_parameters(args.params, known)
    command_line = dict(parse_parameter(p) for p in args.param)
    root = _output_root(args)
    plan = []
    for name in names:
        given = {**common, **sections.get(name, {}), **command_line}
        runs = []
        for variant in variants(notebook_folder(args.notebook_dir) / f"{name}.ipynb"):
            extra = {**variant, **given}
            if extra not in [run for _, run in runs]:
                label = ".".join(str(extra[k]) for k in variant)
                runs.append((label, extra))
        for label, extra in runs:
            _, params = prepare(name, args.profile, Path(root) / "figures",
                                Path(root) / "data", extra, args.notebook_dir)
            plan.append((name, label, extra, params))
    return plan


def plan_reference(notebook: Path) -> str | None:
    """The notebook's plan function (metadata ``hosekit.plan``, ``"module:function"``: see
    :mod:`hosekit.costs`), or ``None`` if it names none."""
    return notebook_metadata(notebook).get("plan")


def local_cores() -> int:
    """The local worker processes a sweep uses: ``$HOSEKIT_WORKERS`` if set, else the cores
    this process may run on."""
    from hosekit.sweeps import worker_count

    return worker_count(None)


def plan_items(plan, args, progress: bool = True) -> tuple[list, dict]:
    """The cost plan of every notebook run of ``plan`` and the timed samples they need:
    ``([(title, work items or None, reason)], samples)`` (see :mod:`hosekit.costs`); a tqdm
    bar over the samples with ``progress``."""
    from hosekit import costs

    runs, samples = [], {}
    for name, label, _, params in plan:
        title = f"{name} [{label}]" if label else name
        reference = plan_reference(notebook_folder(args.notebook_dir) / f"{name}.ipynb")
        if reference is None:
            runs.append((title, None, "no estimate: the notebook names no plan function "
                                      "(metadata hosekit.plan)"))
            continue
        items = costs.plan_function(reference)(**params)
        runs.append((title, items, None))
    probes = costs.probes_of([item for _, items, _ in runs if items for item in items])
    costs.measure(probes, progress=progress, known=samples)
    return runs, samples


def expected_seconds(plan, args) -> list[float | None]:
    """Expected wall time of each notebook run of ``plan`` (``None`` without a plan
    function): on ``args.dask_workers`` workers with ``--scheduler``, else on the local
    cores, from a short timed sample (see :func:`print_estimate`)."""
    from hosekit import costs

    workers = args.dask_workers if args.scheduler else (args.workers or local_cores())
    runs, samples = plan_items(plan, args)
    return [None if items is None else costs.estimate(items, samples).wall_time(workers)
            for _, items, _ in runs]


class RunBar:
    """The runner's progress bar over its notebook runs, with an ETA from the estimate.

    The time left is the estimate of the runs not yet done (:func:`expected_seconds`) plus, per
    run, the mean time the runs done so far took beyond their estimates (0 before the first):
    so it holds from the start, and learns what the estimate leaves out (kernel start, numba
    compilation, plotting, other work on the machine) without multiplying a long run's
    estimate by a short run's start-up. A run without an estimate counts as the mean of those
    with one, or, if none has one, as the mean measured time of the runs done. With
    ``parallel`` runs at once (``--jobs``) the sum is shared among them: each run's measured
    time then includes its share of the cores with the others, which the excess learns."""

    def __init__(self, expected: list[float | None], description: str = "notebooks",
                 parallel: int = 1):
        from tqdm.auto import tqdm

        known = [t for t in expected if t is not None]
        fill = sum(known) / len(known) if known else None
        self.expected = [fill if t is None else t for t in expected]
        self.parallel = parallel
        self.done, self.measured, self.expected_done = 0, 0.0, 0.0
        self._left = list(range(len(expected)))
        self.bar = tqdm(total=len(expected), desc=description, unit="run", file=sys.stderr,
                        bar_format="{l_bar}{bar}| {n_fmt}/{total_fmt} [{elapsed}{postfix}]")
        self._show()

    def left(self) -> float | None:
        """Seconds expected until the last run ends, or None when nothing tells."""
        rest = len(self.expected) - self.done
        if self.expected and self.expected[0] is None:  # no estimate at all
            return None if not self.done else self.measured / self.done * rest / self.parallel
        beyond = 0.0
        if self.done:
            beyond = max((self.measured - self.expected_done) / self.done, 0.0)
        waiting = sum(self.expected[k] for k in self._left)
        return (waiting + beyond * rest) / max(1, min(self.parallel, rest or 1))

    def _show(self):
        from hosekit.costs import duration

        left = self.left()
        self.bar.set_postfix_str("about ? left" if left is None else
                                 f"about {duration(left)} left")

    def finished(self, seconds: float, index: int | None = None):
        """One more run done, in ``seconds``: run number ``index`` (0-based) of the
        expected list, else the first not yet done."""
        index = self._left[0] if index is None or index not in self._left else index
        self._left.remove(index)
        if self.expected[index] is not None:
            self.expected_done += self.expected[index]
        self.done += 1
        self.measured += seconds
        self._show()
        self.bar.update(1)

    def write(self, text: str, error: bool = False):
        self.bar.write(text, file=sys.stderr if error else sys.stdout)

    def close(self):
        self.bar.close()


def _run_bar(plan, args) -> RunBar:
    """A :class:`RunBar` for ``plan``; a failing estimate leaves the bar without one."""
    try:
        expected = expected_seconds(plan, args)
    except Exception as error:  # an estimate must never stop a run
        print(f"[hosekit.run] no ETA: the estimate failed ({type(error).__name__}: {error})",
              file=sys.stderr)
        expected = [None] * len(plan)
    return RunBar(expected)


def print_estimate(plan, args, out=None) -> int:
    """Print, per notebook run of ``plan``, the counts its profile implies and the wall time
    expected on 1 core, on the local cores and on ``args.dask_workers`` Dask workers, from a
    short timed sample (see :mod:`hosekit.costs`). Runs none of the notebooks' cells and
    writes no file; a notebook without a plan function gets a "no estimate" line."""
    from hosekit import costs

    out = out or sys.stdout
    cores = args.workers or local_cores()
    workers = args.dask_workers
    started = time.perf_counter()
    cpu = time.process_time()
    runs, samples = plan_items(plan, args)
    sampled = time.perf_counter() - started
    share = (time.process_time() - cpu) / max(sampled, 1e-9)
    header = (f"{'notebook run':<34} {'train ep.':>9} {'test ep.':>9} {'sim steps':>9} "
              f"{'1 core':>8} {f'{cores} cores':>8} {f'{workers} Dask':>8}")
    print(f"[hosekit.run] estimate for profile {args.profile!r} on this machine "
          f"({sampled:.0f} s of set-up and timed samples, {100 * min(share, 1):.0f} % of a "
          f"core while sampling: other work shares the cores; the times below are for free "
          f"cores)", file=out)
    print(header, file=out)
    totals = [0, 0, 0.0, 0.0, 0.0, 0.0]
    models = []
    for title, items, reason in runs:
        if items is None:
            print(f"{title:<34} {reason}", file=out)
            continue
        result = costs.estimate(items, samples)
        times = (result.seconds_serial, result.wall_time(cores), result.wall_time(workers))
        print(f"{title:<34} {costs.count(result.episodes):>9} {costs.count(result.tests):>9} "
              f"{costs.count(result.sim_steps):>9} "
              + " ".join(f"{costs.duration(t):>8}" for t in times), file=out)
        for k, value in enumerate((result.episodes, result.tests, result.sim_steps, *times)):
            totals[k] += value
        models += result.models
    print(f"{'all':<34} {costs.count(totals[0]):>9} {costs.count(totals[1]):>9} "
          f"{costs.count(totals[2]):>9} "
          + " ".join(f"{costs.duration(t):>8}" for t in totals[3:]), file=out)
    print(f"Measured: the seconds per unit of {len(samples)} kinds of work, timed just now "
          f"on one core (wall time scaled by the core share the sample had). Counted: "
          f"episodes and jobs, from the profile's sizes. Wall time on w workers: each "
          f"sweep's jobs longest first on w free cores as fast as this one; kernel start, "
          f"plotting and file output are not counted.",
          file=out)
    for note in dict.fromkeys(models):
        print(f"Modeled: {note}.", file=out)
    return 0


def _output_root(args) -> Path:
    """``--out``, else the checkout, else the current directory."""
    return Path(args.out if args.out is not None else CHECKOUT or Path.cwd())


JOBS_ENV = "HOSEKIT_JOBS"
"""Notebook runs at once when ``--jobs`` is not given (default: :func:`default_jobs`)."""


def default_jobs() -> int:
    """Notebook runs executed at once: ``$HOSEKIT_JOBS`` if set, else 2 on a machine with two
    or more cores, else 1.

    Two at once, each with its sweeps on every core, fill what one run leaves idle (kernel
    start, numba loading, plots, the last jobs of a sweep) without running more processes
    than a machine's memory holds; on more cores each run's sweeps already use them all."""
    setting = os.environ.get(JOBS_ENV, "").strip()
    if setting:
        try:
            count = int(setting)
        except ValueError:
            count = 0
        if count < 1:
            raise ValueError(f"${JOBS_ENV} must be a positive integer, got {setting!r}")
        return count
    return 2 if local_cores() >= 2 else 1


def _execute_run(name, label, extra, params, profile, figures_dir, data_dir, build,
                 notebook_dir, env, show_output, progress):
    """One notebook run, in this process or a worker: ``(executed copy, failure report or
    None, seconds)``; a failure is reported as text (it must cross a process boundary)."""
    start = time.perf_counter()
    out = Path(build) / _executed_name(name, label, profile)
    try:
        out = execute(name, profile, figures_dir, data_dir, extra, build_dir=build,
                      notebook_dir=notebook_dir, env=env, show_output=show_output, label=label,
                      progress=progress)
    except Exception as error:  # report and go on with the others
        return out, describe_failure(name, error, params, out), time.perf_counter() - start
    return out, None, time.perf_counter() - start


def warmup_references(notebook_dir=None) -> list[str]:
    """The warm-up functions the notebooks of ``notebook_dir`` name in their metadata
    (``hosekit.warmup``, see :mod:`hosekit.warmup`), in the notebooks' order, each once."""
    references = []
    for path in sorted(notebook_folder(notebook_dir).glob("*.ipynb")):
        reference = notebook_metadata(path).get("warmup")
        if reference and reference not in references:
            references.append(reference)
    return references


def _start_warm_up(pool, say, notebook_dir=None):
    """Submit :func:`hosekit.warmup.warm` (the jobs the notebooks of ``notebook_dir``
    declare) to ``pool`` ahead of the notebook runs when this version's numba cache is empty
    (a fresh clone, an edit); the future, or None."""
    from hosekit import warmup

    if os.environ.get(WARMUP_ENV, "").strip().lower() in ("0", "false", "no", "off"):
        return None
    try:
        if not warmup.cache_is_cold():
            return None
        references = warmup_references(notebook_dir)
    except Exception:  # a warm-up must never stop a run
        return None
    say("[hosekit.run] numba's cache is empty: compiling the learning notebooks' kernels once, "
        "beside the first notebook run (hosekit.warmup)")
    return pool.submit(warmup.warm, references)


def _report_warm_up(future, say):
    try:
        done = future.result()
    except Exception as error:  # the notebooks compile what they need themselves
        say(f"[hosekit.run] warm-up failed ({type(error).__name__}: {error}); the notebooks "
            f"compile their kernels themselves")
        return
    say(f"[hosekit.run] kernels compiled in {sum(s for _, s in done):.0f} s "
        f"({len(done)} warm-up jobs)")


def warm_up(notebook_dir=None) -> int:
    """``--warm-up`` (run by ``make env``): compile the kernels the notebooks declare, in this
    process, and print one line saying how long it took (or that the cache was already
    warm)."""
    from hosekit import warmup

    if not warmup.cache_is_cold():
        print("[hosekit.run] numba's kernels are already compiled for this version "
              f"({os.environ.get('NUMBA_CACHE_DIR')})", flush=True)
        return 0
    print("[hosekit.run] compiling the GEDS and learning kernels once (numba, into "
          f"{os.environ.get('NUMBA_CACHE_DIR')}) ...", flush=True)
    started = time.perf_counter()
    os.environ[NOTICE_ENV] = "0"  # this line says it already
    done = warmup.warm(warmup_references(notebook_dir))
    print(f"[hosekit.run] kernels compiled in {time.perf_counter() - started:.0f} s "
          f"({len(done)} warm-up jobs); later runs load them from the cache", flush=True)
    return 0


def _run_all(runs, args, env, figures_dir, data_dir, jobs, say):
    """Execute ``runs`` (``(number, name, label, extra, params)``), ``jobs`` at a time; yield
    ``(number, title, executed copy, failure report or None, seconds)`` as each ends.

    With ``jobs`` > 1 each run is a spawned process of its own (papermill's kernel client is
    not made for threads), started in plan order as a slot frees; papermill's per-cell bar is
    off then (the runner's own bar stays)."""
    def call(number, name, label, extra, params, progress):
        return (name, label, extra, params, args.profile, figures_dir, data_dir, args.build,
                args.notebook_dir, env, args.show_output, progress)

    def title(name, label):
        return f"{name} [{label}]" if label else name

    total = len(runs)
    if jobs <= 1:
        for number, name, label, extra, params in runs:
            say(f"[hosekit.run] [{number}/{total}] {title(name, label)} "
                f"(profile={args.profile}) ...")
            out, error, seconds = _execute_run(*call(number, name, label, extra, params,
                                                      show_progress()))
            yield number, title(name, label), out, error, seconds
        return
    import multiprocessing
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    pool = ProcessPoolExecutor(jobs, mp_context=multiprocessing.get_context("spawn"))
    try:
        futures = {}
        warming = _start_warm_up(pool, say, args.notebook_dir)
        for number, name, label, extra, params in runs:
            futures[pool.submit(_execute_run, *call(number, name, label, extra, params,
                                                    False))] = (number, name, label, params)
        say(f"[hosekit.run] {total} notebook run(s), {jobs} at a time "
            f"(profile={args.profile}; --jobs 1 runs one after another)")
        pending = set(futures) | ({warming} if warming is not None else set())
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            if warming in finished:
                finished.discard(warming)
                _report_warm_up(warming, say)
            for future in sorted(finished, key=lambda f: futures[f][0]):
                number, name, label, params = futures[future]
                try:
                    out, error, seconds = future.result()
                except Exception as lost:  # the worker died: not a notebook failure report
                    out = Path(args.build) / _executed_name(name, label, args.profile)
                    error, seconds = describe_failure(name, lost, params, out), 0.0
                yield number, title(name, label), out, error, seconds
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def main(argv=None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    if args.warm_up:
        return warm_up(args.notebook_dir)
    try:
        plan = _plan(args)
    except ValueError as error:
        parser.error(str(error))  # exits with status 2 before anything has run
    folder = notebook_folder(args.notebook_dir)
    if args.list:  # every notebook, those whose optional extra is missing marked
        for name in args.notebooks or list_notebooks(args.notebook_dir):
            declared = declared_parameters(folder / f"{name}.ipynb")
            needs = missing_requirements(folder / f"{name}.ipynb")
            print(f"{name}: " + ", ".join(f"{k}={v.get('default')}" for k, v in declared.items())
                  + (f" (not run: needs {', '.join(needs)}; {INSTALL_EXTRA})" if needs else ""))
        return 0
    if not args.notebooks:
        for name in list_notebooks(args.notebook_dir):
            if missing_requirements(folder / f"{name}.ipynb"):
                print(f"[hosekit.run] {name} skipped: it needs an optional extra that is not "
                      f"installed ({INSTALL_EXTRA})", file=sys.stderr)
    if args.estimate:
        return print_estimate(plan, args)

    env = {key: str(value) for key, value in ((SCHEDULER_ENV, args.scheduler),
                                              (WORKERS_ENV, args.workers),
                                              (CACHE_ENV, args.cache))
           if value is not None}
    root = _output_root(args)
    figures_dir, data_dir = Path(root) / "figures", Path(root) / "data"
    failures, started = [], time.perf_counter()
    bar = _run_bar(plan, args) if show_progress() else None

    def say(text: str, error: bool = False):
        if bar is not None:
            bar.write(text, error)
        else:
            print(text, file=sys.stderr if error else sys.stdout, flush=True)

    runs = [(number, name, label, extra, params)
            for number, (name, label, extra, params) in enumerate(plan, start=1)]
    jobs = 1 if args.show_output else min(args.jobs or default_jobs(), len(runs))
    if bar is not None:
        bar.parallel = jobs
    try:
        for number, title, out, error, seconds in _run_all(runs, args, env, figures_dir,
                                                           data_dir, jobs, say):
            if bar is not None:
                bar.finished(seconds, number - 1)
            if error is not None:
                failures.append(title)
                say(error, error=True)
            else:
                say(f"[hosekit.run] {title} done in {seconds:.0f} s -> {out}")
    finally:
        if bar is not None:
            bar.close()
    if args.out is None and CHECKOUT is not None and not failures:
        update_readme(CHECKOUT / "README.md", data_dir=data_dir)  # never with stale rows
    elapsed = time.perf_counter() - started
    if failures:
        print(f"[hosekit.run] {len(failures)} of {len(plan)} notebook(s) failed in "
              f"{elapsed:.0f} s: {failures}", file=sys.stderr)
        return 1
    print(f"[hosekit.run] {len(plan)} notebook(s) done in {elapsed:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
