import pytest

from motorgen.cli import main as motorgen_main


@pytest.fixture(scope="session")
def motor_dir(tmp_path_factory):
    """Six real motorgen motors (millimetre STLs + manifest), generated once per test session."""
    out = tmp_path_factory.mktemp("motors")
    assert motorgen_main(["--n", "6", str(out), "--workers", "1"]) == 0
    return out


@pytest.fixture
def make(motor_dir):
    """An environment on the session's motors (all splits: six motors hold few held-out seeds)."""
    from agents.env import make_env

    envs = []

    def _make(**kwargs):
        env = make_env(**{"motors": str(motor_dir), "split": "all", "n_samples": 4000, **kwargs})
        envs.append(env)
        return env

    yield _make
    for env in envs:
        env.close()
