"""hosekit.linalg: NumPy's products and solves in a fixed order, so that results do not depend
on the BLAS kernel the CPU selects."""

import os
import platform
import subprocess
import sys

import numpy as np
import pytest

from hosekit import linalg


def test_products_solves_and_norms_agree_with_numpy_to_rounding():
    rng = np.random.default_rng(3)
    a = rng.standard_normal((7, 5))
    b = rng.standard_normal((5, 3))
    v = rng.standard_normal(5)
    np.testing.assert_allclose(linalg.matmul(a, b), a @ b, rtol=1e-13, atol=1e-14)
    np.testing.assert_allclose(linalg.matmul(a, v), a @ v, rtol=1e-13, atol=1e-14)
    np.testing.assert_allclose(linalg.matmul(v, b), v @ b, rtol=1e-13, atol=1e-14)
    assert linalg.matmul(v, v) == pytest.approx(v @ v, rel=1e-14)
    m = rng.standard_normal((6, 6)) + 6 * np.eye(6)
    rhs = rng.standard_normal((6, 2))
    np.testing.assert_allclose(linalg.solve(m, rhs), np.linalg.solve(m, rhs), rtol=1e-12)
    np.testing.assert_allclose(linalg.solve(m, rhs[:, 0]), np.linalg.solve(m, rhs[:, 0]),
                               rtol=1e-12)
    np.testing.assert_allclose(linalg.inv(m) @ m, np.eye(6), atol=1e-13)
    assert linalg.norm(v) == pytest.approx(np.linalg.norm(v), rel=1e-15)
    # pivoting: a zero leading entry is not a singular matrix
    np.testing.assert_allclose(linalg.solve([[0.0, 1.0], [2.0, 0.0]], [3.0, 4.0]), [2.0, 3.0])


def test_bad_shapes_and_singular_matrices_are_refused():
    with pytest.raises(ValueError, match="do not align"):
        linalg.matmul(np.ones((2, 3)), np.ones((2, 3)))
    with pytest.raises(ValueError, match="1-D or 2-D"):
        linalg.matmul(np.ones((2, 2, 2)), np.ones(2))
    with pytest.raises(ValueError, match="square"):
        linalg.solve(np.ones((2, 3)), np.ones(2))
    with pytest.raises(np.linalg.LinAlgError, match="singular"):
        linalg.solve([[1.0, 2.0], [2.0, 4.0]], [1.0, 1.0])
    with pytest.raises(ValueError, match="1-D vector"):
        linalg.norm(np.ones((2, 2)))


# A Q-learning run on the physical reading (laying, GEDS moves, state variables, rewards) and a
# static cantilever: before hosekit.linalg, these differed between OpenBLAS's kernels.
_WORKLOAD = """
import hashlib
import numpy as np
from hosekit.agents import make_agent
from hosekit.ch2.validation import cantilever_tip
from hosekit.ch5.single import DeployRun
from hosekit.deploy import HoseDeployEnv
from hosekit.geds import HoseParams
config = DeployRun.for_reading("physical", state_model="X0", algorithm="q_learning")
env = HoseDeployEnv(config.task, hose_params=config.hose, state_pool=True)
agent = make_agent(config.algorithm, env, config.settings(), rng=np.random.default_rng(5))
history = agent.train(env, 150, deterministic=True, progress=False)
digest = hashlib.sha1(agent.q.tobytes())
digest.update(np.ascontiguousarray(env.hose.control_points).tobytes())
digest.update(history[["return", "length"]].to_numpy(dtype=float).tobytes())
digest.update(np.float64(cantilever_tip(HoseParams(), 1e-3, 20)["simulated"]).tobytes())
print(digest.hexdigest())
"""


@pytest.mark.skipif(platform.machine() not in ("x86_64", "AMD64"),
                    reason="OPENBLAS_CORETYPE names x86 kernels")
def test_results_do_not_depend_on_the_blas_kernel():
    flags = _cpu_flags()
    variants = {"host": {}, "Prescott": {"OPENBLAS_CORETYPE": "Prescott"}}  # SSE3's kernels
    if "avx2" in flags:
        variants["Haswell"] = {"OPENBLAS_CORETYPE": "Haswell"}
    if "avx512f" in flags:  # NumPy's own loops as on an AVX2 host (no AVX-512 dispatch)
        variants["NumPy without AVX-512"] = {"NPY_DISABLE_CPU_FEATURES": "X86_V4,AVX512_ICL"}
    digests = {}
    for name, extra in variants.items():
        env = {**os.environ, **extra}
        out = subprocess.run([sys.executable, "-c", _WORKLOAD], env=env, capture_output=True,
                             text=True, timeout=600)
        assert out.returncode == 0, out.stderr[-2000:]
        digests[name] = out.stdout.strip()
    assert len(set(digests.values())) == 1, digests


def _cpu_flags() -> str:
    try:
        with open("/proc/cpuinfo") as info:
            return info.read()
    except OSError:
        return ""
